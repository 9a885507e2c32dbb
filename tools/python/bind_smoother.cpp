// rins.smooth: the iterated offline smoother, run as `rins smooth` runs it.

#include <functional>
#include <map>
#include <optional>

#include "convert.hpp"
#include "filter/offline/report.hpp"
#include "filter/offline/smoother.hpp"
#include "tools/csv.hpp"
#include "tools/offline.hpp"

namespace rins::python {
namespace {

template <class T>
T choice(const std::map<std::string, T>& options, const std::string& given, const char* what) {
  const auto it = options.find(given);
  if (it != options.end()) return it->second;
  std::string names;
  for (const auto& [name, value] : options) names += (names.empty() ? "" : ", ") + name;
  throw py::value_error(std::string(what) + " must be one of " + names + ", not '" + given + "'");
}

py::dict result_dict(const config::Scenario& scenario, const filter::IteratedSmoothing& r, double t0,
                     std::size_t samples) {
  py::dict d;
  d["t0"] = t0;
  d["t_end"] = r.t_end;
  d["samples"] = samples;
  d["calibration"] = parameters_dict(r.calibration_end);
  d["residual"] = filter::with_layout(r.layout, [&]<class L>(L) {
    return Eigen::VectorXd(filter::calibration_residual<L>(r.calibration_end, scenario.prior));
  });
  d["sigma"] = r.sigma_end;
  d["cal_covariance"] = r.cal_covariance_end;
  d["calibration_t0"] = parameters_dict(r.calibration);
  d["sigma_t0"] = r.sigma;
  d["cal_covariance_t0"] = r.cal_covariance;
  d["iterations"] = r.iterations;
  d["correction_norms"] = r.correction_norms;
  d["steps"] = r.steps;
  d["zupts"] = r.zupts;
  return d;
}

py::dict smooth(const config::Scenario& scenario, const std::optional<DoubleArray>& t,
                const std::optional<DoubleArray>& dtheta, const std::optional<DoubleArray>& dvel,
                const std::optional<DoubleArray>& enc, const std::string& method, const std::string& cholmod,
                int iterations) {
  tools::SmoothOptions options;
  options.kind = choice<filter::SmootherKind>({{"fixed-point", filter::SmootherKind::FixedPoint},
                                               {"batch", filter::SmootherKind::Batch},
                                               {"rts", filter::SmootherKind::Rts}},
                                              method, "method");
  options.method = choice<filter::BatchMethod>(
      {{"supernodal", filter::BatchMethod::Supernodal},
       {"simplicial", filter::BatchMethod::Simplicial}},
      cholmod, "cholmod");
  options.iterations = iterations;
  if (iterations < 1) throw py::value_error("iterations must be >= 1");

  const int given = int(t.has_value()) + int(dtheta.has_value()) + int(dvel.has_value()) + int(enc.has_value());
  if (given == 0) {  // the scenario's simulation, exactly as `rins smooth` without --log
    tools::SampleSource source;
    source.simulation = scenario.sim;
    tools::SmoothRun run;
    {
      py::gil_scoped_release release;
      run = tools::smooth_source(scenario, source, options);
    }
    return result_dict(scenario, run.result, run.t0, run.samples);
  }
  if (given != 4) throw py::value_error("give all of t, dtheta, dvel, enc, or none (simulate the scenario)");

  // A log in memory: row 0 the initial epoch, the rest replayed once per iteration, with the
  // start of tools::smooth_source.
  const auto n = static_cast<std::size_t>(t->ndim() == 1 ? t->shape(0) : 0);
  check_shape(*t, "t", n, 0);
  check_shape(*dtheta, "dtheta", n, 3);
  check_shape(*dvel, "dvel", n, 3);
  check_shape(*enc, "enc", n, 2);
  if (n < 2) throw py::value_error("the log needs the initial epoch and at least one sample");
  const double *pt = t->data(), *pdt = dtheta->data(), *pdv = dvel->data(), *pe = enc->data();
  const models::ImuSample first = sample_at(pt, pdt, pdv, pe, 0);
  const filter::RunStart start{tools::initial_nav_state(scenario, first), first, scenario.prior,
                               scenario.sim.site.position};
  const filter::SampleReplay replay = [&](const std::function<void(const models::ImuSample&)>& sink) {
    for (std::size_t i = 1; i < n; ++i) {
      const models::ImuSample s = sample_at(pt, pdt, pdv, pe, i);
      try {
        sink(s);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("row " + std::to_string(i) + " (t = " + tools::format_double(s.t) +
                                    " s): " + e.what());
      }
    }
  };
  filter::IteratedSmoothing result;
  {
    py::gil_scoped_release release;
    result = filter::iterated_smooth(scenario.filter, start, replay, options.iterations, options.kind,
                                     options.method);
  }
  return result_dict(scenario, result, first.t, n - 1);
}

}  // namespace

void bind_smoother(py::module_& m) {
  m.def("smooth", &smooth, py::arg("scenario"), py::arg("t") = py::none(), py::arg("dtheta") = py::none(),
        py::arg("dvel") = py::none(), py::arg("enc") = py::none(), py::kw_only(), py::arg("method") = "fixed-point",
        py::arg("cholmod") = "supernodal", py::arg("iterations") = 3,
        "The iterated offline smoother (the filter's linear model, re-linearized about the smoothed "
        "trajectory), as `rins smooth`. Without arrays it simulates the scenario; with a log (t (N,) s, "
        "dtheta (N,3) rad, dvel (N,3) m/s, enc (N,2) rad; row 0 the initial epoch) it smooths that.\n"
        "method: 'fixed-point' (default, as rins smooth), 'batch' (sparse least squares, CHOLMOD) or 'rts'; cholmod: 'supernodal' or 'simplicial'; "
        "iterations: re-linearizations at most.\n"
        "Returns a dict: t0, t_end s; samples; calibration at t_end (the biases smoothed there; same keys as "
        "CalibrationFilter.estimate); residual (kCal,) to the prior, SI, in the order of the scenario's layout "
        "(paper: 12, calibration_state_names); sigma (kSize,) at t_end, order state_names (batch: zero for the "
        "navigation states, not computed); cal_covariance (kCal,kCal); the same at t0 (calibration_t0, sigma_t0, cal_covariance_t0); iterations, "
        "correction_norms (size of each correction in prior sigma), steps, zupts. Runs without the GIL.");
}

}  // namespace rins::python
