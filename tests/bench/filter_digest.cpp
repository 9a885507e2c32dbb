// A check for speed work on the filter, not a test: runs the online calibration filter over the
// whole of config/zhang2015.yaml (1 h at 20 Hz) for every layout, with the covariance at 10 Hz
// and at every sample, and writes the end state (attitude quaternion, velocity, position, the
// calibration states in layout order, P, the innovation log-likelihood) as exact decimal doubles.
//   rins_filter_digest write FILE           run and write
//   rins_filter_digest compare FILE_A FILE_B
// compare prints, per run, the largest difference of P relative to √(P_ii P_jj) of A, of each
// calibration state relative to its σ and to its value, of the velocity relative to its σ, of the
// attitude (rad) and of the log-likelihood (relative); exit 2 on a malformed file.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "filter/calibration_filter.hpp"
#include "models/simulator.hpp"

namespace {

using Values = std::map<std::string, std::vector<double>>;  // "<run> <field>" -> values

template <class L>
void run(const rins::config::Scenario& sc, const rins::models::ImuSample& first, const rins::nav::NavState& x0,
         const std::vector<rins::models::ImuSample>& samples, double prop_hz, std::ostream& out) {
  rins::filter::FilterConfig cfg = sc.filter;
  cfg.layout = L::kind;
  cfg.propagation_rate_hz = prop_hz;
  rins::filter::CalibrationFilterT<L> f(cfg, x0, first, sc.prior, sc.sim.site.position);
  for (const auto& s : samples)
    if (!rins::filter::consumed(f.push(s))) throw std::runtime_error("the filter refused a sample");
  const std::string name = std::string(L::name) + "/" + std::to_string(static_cast<int>(prop_hz));
  auto line = [&](const char* field, const auto& v) {
    out << name << ' ' << field;
    for (Eigen::Index i = 0; i < v.size(); ++i) out << ' ' << std::setprecision(17) << v(i);
    out << '\n';
  };
  const rins::nav::NavState& x = f.nav_state();
  line("q", x.q_s_n.coeffs());
  line("v", x.v_n);
  line("pos", Eigen::Vector3d(x.position.lat_rad, x.position.lon_rad, x.position.height_m));
  line("cal", rins::filter::parameters_of<L>(f.estimate().calibration));
  line("P", f.covariance().reshaped());
  line("loglik", Eigen::Matrix<double, 1, 1>(f.stats().log_likelihood));
}

Values read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  Values v;
  std::string text;
  int n = 0;
  while (std::getline(in, text)) {
    ++n;
    std::istringstream ls(text);
    std::string run, field;
    if (!(ls >> run >> field)) throw std::runtime_error(path + ":" + std::to_string(n) + ": expected '<run> <field> values'");
    std::vector<double>& d = v[run + " " + field];
    double x;
    while (ls >> x) d.push_back(x);
    if (!ls.eof()) throw std::runtime_error(path + ":" + std::to_string(n) + ": not a number");
  }
  return v;
}

int compare(const std::string& pa, const std::string& pb) {
  const Values a = read(pa), b = read(pb);
  if (a.size() != b.size()) throw std::runtime_error("the files hold different runs");
  for (const auto& [key, va] : a) {
    if (key.size() < 2 || key.substr(key.size() - 2) != " P") continue;
    const std::string run = key.substr(0, key.size() - 2);
    auto get = [&](const Values& m, const std::string& f, const std::string& path) {
      const auto it = m.find(run + " " + f);
      if (it == m.end()) throw std::runtime_error(path + ": no '" + run + " " + f + "'");
      return it->second;
    };
    const std::vector<double> Pa = va, Pb = get(b, "P", pb);
    const auto N = static_cast<std::size_t>(std::lround(std::sqrt(static_cast<double>(Pa.size()))));
    if (N * N != Pa.size() || Pb.size() != Pa.size()) throw std::runtime_error(run + ": P sizes differ");
    double dP = 0.0;
    for (std::size_t j = 0; j < N; ++j)
      for (std::size_t i = 0; i < N; ++i)
        dP = std::max(dP, std::abs(Pa[j * N + i] - Pb[j * N + i]) / std::sqrt(Pa[i * N + i] * Pa[j * N + j]));
    const std::vector<double> ca = get(a, "cal", pa), cb = get(b, "cal", pb);
    double dcal_sigma = 0.0, dcal_rel = 0.0;
    const std::size_t nav = N - ca.size();
    for (std::size_t k = 0; k < ca.size(); ++k) {
      const double d = std::abs(ca[k] - cb[k]);
      dcal_sigma = std::max(dcal_sigma, d / std::sqrt(Pa[(nav + k) * N + nav + k]));
      if (ca[k] != 0.0) dcal_rel = std::max(dcal_rel, d / std::abs(ca[k]));
    }
    const std::vector<double> vel_a = get(a, "v", pa), vel_b = get(b, "v", pb);
    double dv = 0.0;
    for (std::size_t k = 0; k < 3; ++k) dv = std::max(dv, std::abs(vel_a[k] - vel_b[k]) / std::sqrt(Pa[(3 + k) * N + 3 + k]));
    const std::vector<double> qa = get(a, "q", pa), qb = get(b, "q", pb);
    double dq = 0.0;
    for (std::size_t k = 0; k < 4; ++k) dq = std::max(dq, 2.0 * std::abs(qa[k] - qb[k]));
    const double la = get(a, "loglik", pa)[0], lb = get(b, "loglik", pb)[0];
    std::printf("%-20s P/sqrt(PiiPjj) %.2e  cal/sigma %.2e  cal/value %.2e  v/sigma %.2e  attitude %.2e rad  loglik %.2e\n",
                run.c_str(), dP, dcal_sigma, dcal_rel, dv, dq, std::abs(la - lb) / std::abs(la));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "compare" && argc == 4) return compare(argv[2], argv[3]);
    if (mode != "write" || argc != 3) {
      std::cerr << "usage: rins_filter_digest write FILE | compare FILE_A FILE_B\n";
      return 2;
    }
    const rins::config::Scenario sc = rins::config::load_scenario(std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml");
    rins::models::Simulator sim(sc.sim);
    const rins::models::ImuSample first = sim.initial_sample();
    rins::nav::NavState x0;
    x0.q_s_n = sim.initial_truth().q_s_n;
    x0.position = sc.sim.site.position;
    std::vector<rins::models::ImuSample> samples;
    rins::models::ImuSample s;
    rins::models::TruthState t;
    while (sim.next(s, t)) samples.push_back(s);
    std::ofstream out(argv[2]);
    if (!out) throw std::runtime_error(std::string(argv[2]) + ": cannot write");
    for (const double hz : {10.0, 0.0}) {
      run<rins::filter::PaperLayout>(sc, first, x0, samples, hz, out);
      run<rins::filter::FullLayout>(sc, first, x0, samples, hz, out);
      run<rins::filter::FullGyroScaleLayout>(sc, first, x0, samples, hz, out);
    }
    std::cerr << samples.size() << " samples, " << samples.back().t - first.t << " s\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rins_filter_digest: " << e.what() << '\n';
    return 2;
  }
}
