// rins.CalibrationFilter: the online calibration filter, built from a scenario as
// `rins calibrate` builds it.

#include <memory>
#include <optional>

#include "convert.hpp"
#include "filter/alignment.hpp"
#include "filter/calibration_filter.hpp"
#include "filter/engine.hpp"
#include "filter/offline/report.hpp"
#include "tools/csv.hpp"
#include "tools/pipeline.hpp"

namespace rins::python {
namespace {

using L = filter::DefaultLayout;

/// Pushes one sample into the filter. Returns the reason when the filter refused it (it is then
/// left as it was), nothing when it took it. The one place that knows how push() reports a
/// refusal; runs without the GIL.
std::optional<std::string> push_one(filter::CalibrationFilter& f, const models::ImuSample& sample) {
  const filter::PushStatus status = f.push(sample);
  if (filter::consumed(status)) return std::nullopt;
  return f.refusal_message(status, sample);
}

py::list state_names() {
  py::list names;
  for (const auto& n : L::state_names) names.append(py::str(std::string(n)));
  return names;
}

class FilterBinding {
 public:
  FilterBinding(const config::Scenario& scenario, const models::ImuSample& first)
      : f_(std::make_unique<filter::CalibrationFilter>(scenario.filter, tools::initial_nav_state(scenario, first),
                                                       first, scenario.prior, scenario.sim.site.position)) {}

  explicit FilterBinding(filter::CalibrationFilter&& f) : f_(std::make_unique<filter::CalibrationFilter>(std::move(f))) {}

  /// --align S of the CLI over arrays: the aligner fed row by row until done; the filter that
  /// continues from there, the alignment as a dict and the number of rows it used.
  static py::tuple aligned(const config::Scenario& scenario, const models::ImuSample& first, double window_s,
                           const DoubleArray& t, const DoubleArray& dtheta, const DoubleArray& dvel,
                           const DoubleArray& enc) {
    const auto n = static_cast<std::size_t>(t.ndim() == 1 ? t.shape(0) : 0);
    check_shape(t, "t", n, 0);
    check_shape(dtheta, "dtheta", n, 3);
    check_shape(dvel, "dvel", n, 3);
    check_shape(enc, "enc", n, 2);
    filter::AlignmentConfig a;
    a.window_s = window_s;
    std::optional<filter::Aligner> aligner;
    try {
      aligner.emplace(scenario.filter, scenario.prior, scenario.sim.site.position, a, first);
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
    std::size_t i = 0;
    for (; i < n && !aligner->done() && aligner->phase() != filter::AlignPhase::Failed; ++i) {
      const models::ImuSample sample = sample_at(t.data(), dtheta.data(), dvel.data(), enc.data(), i);
      const filter::PushStatus st = aligner->push(sample);
      if (!filter::consumed(st))
        throw py::value_error("row " + std::to_string(i) + " (t = " + tools::format_double(sample.t) +
                              " s): alignment: " + filter::to_string(st));
    }
    if (aligner->phase() == filter::AlignPhase::Failed)
      throw py::value_error(std::string("alignment failed at row ") + std::to_string(i - 1) + ": " +
                            filter::to_string(aligner->failure()));
    if (!aligner->done())
      throw py::value_error("the alignment window (" + tools::format_double(window_s) +
                            " s) is longer than the rows given");
    const filter::AlignmentResult& r = aligner->result();
    py::dict d;
    d["t_start"] = r.t_start;
    d["t_coarse"] = r.t_coarse;
    d["t_end"] = r.t_end;
    d["heading_rad"] = r.angles.heading_rad;
    d["pitch_rad"] = r.angles.pitch_rad;
    d["roll_rad"] = r.angles.roll_rad;
    d["angles_sigma_rad"] = r.angles_sigma;
    d["C_b_n"] = r.C_b_n;
    d["P_phi"] = r.P_phi;
    d["nav_state"] = nav_state_dict(r.state);
    d["calibration"] = parameters_dict(r.calibration);
    d["zupts_accepted"] = r.zupts_accepted;
    d["zupts_rejected"] = r.zupts_rejected;
    return py::make_tuple(FilterBinding(std::move(*aligner).release()), d, i);
  }

  std::size_t push(const DoubleArray& t, const DoubleArray& dtheta, const DoubleArray& dvel, const DoubleArray& enc) {
    const auto n = static_cast<std::size_t>(t.ndim() == 1 ? t.shape(0) : 0);
    check_shape(t, "t", n, 0);
    check_shape(dtheta, "dtheta", n, 3);
    check_shape(dvel, "dvel", n, 3);
    check_shape(enc, "enc", n, 2);
    std::size_t i = 0;
    std::optional<std::string> refused;
    models::ImuSample sample;
    {
      py::gil_scoped_release release;
      for (; i < n; ++i) {
        sample = sample_at(t.data(), dtheta.data(), dvel.data(), enc.data(), i);
        if ((refused = push_one(*f_, sample))) break;
      }
    }
    if (refused)
      throw py::value_error("row " + std::to_string(i) + " (t = " + tools::format_double(sample.t) +
                            " s): " + *refused + " (the filter took the rows before it and is as after them)");
    return n;
  }

  void push_sample(const models::ImuSample& sample) {
    if (const auto refused = push_one(*f_, sample))
      throw py::value_error("t = " + tools::format_double(sample.t) + " s: " + *refused);
  }

  py::dict estimate() const {
    const filter::Estimate e = f_->estimate();
    py::dict d;
    d["t"] = e.t;
    d["calibration"] = parameters_dict(e.calibration);
    d["residual"] = filter::CalibrationVector(filter::estimated_residual(e, f_->prior()));
    d["sigma"] = e.sigma;
    d["error_state"] = e.error_state;
    d["state_names"] = state_names();
    return d;
  }

  py::dict stats() const {
    const filter::FilterStats& s = f_->stats();
    py::dict d;
    d["samples"] = s.samples;
    d["propagations"] = s.propagations;
    d["zupt_accepted"] = s.zupt_accepted;
    d["zupt_rejected"] = s.zupt_rejected;
    d["zupt_skipped"] = s.zupt_skipped;
    d["position_accepted"] = s.position_accepted;
    d["position_rejected"] = s.position_rejected;
    d["zupt_not_stationary"] = s.zupt_not_stationary;
    d["velocity_fix_accepted"] = s.velocity_fix_accepted;
    d["velocity_fix_rejected"] = s.velocity_fix_rejected;
    d["position_fix_accepted"] = s.position_fix_accepted;
    d["position_fix_rejected"] = s.position_fix_rejected;
    d["zupt_nis_sum"] = s.zupt_nis_sum;
    d["health_failures"] = s.health_failures;
    d["last_zupt_t"] = s.last_zupt_t;
    d["last_zupt_nis"] = s.last_zupt_nis;
    d["last_zupt_innovation"] = s.last_zupt_innovation;
    d["last_zupt_accepted"] = s.last_zupt_accepted;
    d["log_likelihood"] = s.log_likelihood;
    return d;
  }

  void set_stationary(bool still) { f_->set_stationary(still); }
  std::string update_velocity(const Eigen::Vector3d& v_n, const Eigen::Vector3d& sigma) {
    return filter::to_string(f_->update_velocity(v_n, sigma));
  }
  std::string update_position(double lat_rad, double lon_rad, double height_m, const Eigen::Vector3d& sigma) {
    return filter::to_string(f_->update_position(models::Geodetic{lat_rad, lon_rad, height_m}, sigma));
  }
  py::dict model() const {
    const filter::ModelVerdict v = filter::model_verdict(f_->stats(), f_->config().gate_chi2);
    py::dict d;
    d["fit"] = filter::to_string(v.fit);
    d["zupts"] = v.zupts;
    d["rejected_fraction"] = v.rejected_fraction;
    d["nis_mean"] = v.nis_mean;
    d["nis_low"] = v.nis_low;
    d["nis_high"] = v.nis_high;
    d["reason"] = v.reason;
    return d;
  }
  py::bytes save() const {
    const std::vector<std::uint8_t> b = f_->save();
    return py::bytes(reinterpret_cast<const char*>(b.data()), b.size());
  }
  void restore(const config::Scenario& scenario, const py::bytes& snapshot) {
    const std::string b = snapshot;
    const auto* p = reinterpret_cast<const std::uint8_t*>(b.data());
    f_ = std::make_unique<filter::CalibrationFilter>(
        filter::CalibrationFilter::restore(scenario.filter, std::span<const std::uint8_t>(p, b.size())));
  }

  filter::Matrix covariance() const { return f_->covariance(); }
  py::dict nav_state() const { return nav_state_dict(f_->nav_state()); }
  py::dict prior() const { return parameters_dict(f_->prior()); }
  std::string health_message() const { return f_->health_message(); }

 private:
  std::unique_ptr<filter::CalibrationFilter> f_;
};

}  // namespace

void bind_filter(py::module_& m) {
  py::class_<FilterBinding>(m, "CalibrationFilter",
                            "The online calibration filter (closed-loop error-state EKF with ZUPTs) built from a "
                            "scenario as `rins calibrate` builds it: the initial navigation state from the site, "
                            "the first sample's encoder angles and nav.initial; the scenario's prior as the "
                            "compensation; the filter section as its settings.")
      .def(py::init<const config::Scenario&, const models::ImuSample&>(), py::arg("scenario"),
           py::arg("first_sample"),
           "first_sample: the initial epoch t0 (row 0 of a log: ImuSample.from_log(log)). Raises ValueError on "
           "an impossible filter configuration.")
      .def_static("aligned", &FilterBinding::aligned, py::arg("scenario"), py::arg("first_sample"),
                  py::arg("window_s"), py::arg("t"), py::arg("dtheta"), py::arg("dvel"), py::arg("enc"),
                  "The site attitude is not known (rins calibrate --align S): align over the first window_s "
                  "seconds of the rows (arrays as push) with the scenario's prior, filter and site position; returns "
                  "(filter, alignment, rows_used): the filter that continues from the end of the window (push the "
                  "rows from rows_used on), the alignment as a dict (t_start, t_coarse, t_end s; heading_rad, "
                  "pitch_rad, roll_rad and angles_sigma_rad (3,) of the base; C_b_n (3,3); P_phi (3,3) rad^2 ENU; "
                  "nav_state; calibration; zupts_accepted, zupts_rejected). Raises ValueError when the alignment "
                  "fails (the unit moved, ...) or the rows end before the window does.")
      .def("push", &FilterBinding::push, py::arg("t"), py::arg("dtheta"), py::arg("dvel"), py::arg("enc"),
           "Push every row, in order: t (N,) s, increasing, after the first sample's; dtheta (N,3) rad and "
           "dvel (N,3) m/s, increments over (t - dt, t], frame s; enc (N,2) encoder angles (x, z), rad. "
           "Returns N. Raises ValueError at the first row the filter refuses (non-finite value, time not "
           "increasing): the rows before it stay pushed. Runs without the GIL.")
      .def("push_sample", &FilterBinding::push_sample, py::arg("sample"), "Push one ImuSample.")
      .def("estimate", &FilterBinding::estimate,
           "The estimate now, a dict: t s; calibration: the values the compensation now uses (gyro_bias (3,) "
           "rad/s, accel_bias (3,) m/s^2, beta_ax, beta_ay rad, lever_arm (3,3) m: row i the position of "
           "accelerometer x, y, z in s relative to the rotation centre, ... all ImuParameters); residual (12,): "
           "the estimated calibration states relative to the prior (SI, order calibration_state_names); sigma "
           "(21,): sqrt(diag P), SI, order state_names (attitude rad ENU, velocity m/s ENU, position m ENU, "
           "then the calibration states); error_state (21,): not yet fed back (zero in closed loop); "
           "state_names.")
      .def("set_stationary", &FilterBinding::set_stationary, py::arg("still"),
           "The host's stationarity flag: True (the default) = the base stands still, ZUPTs at every due epoch; "
           "False = moving, no ZUPT until it is set again.")
      .def("update_velocity", &FilterBinding::update_velocity, py::arg("v_n"), py::arg("sigma"),
           "External velocity of the rotation centre (3,) m/s ENU with sigma (3,) m/s, valid at the last pushed "
           "sample; gated and fed back. Returns the status ('accepted', 'rejected by the gate', ...).")
      .def("update_position", &FilterBinding::update_position, py::arg("lat_rad"), py::arg("lon_rad"),
           py::arg("height_m"), py::arg("sigma"),
           "External position of the rotation centre (geodetic, rad, m) with sigma (3,) m per ENU axis; returns "
           "the status as update_velocity.")
      .def("model", &FilterBinding::model,
           "The model verdict so far: fit ('fits', 'does not fit', 'too early'), zupts, rejected_fraction, "
           "nis_mean with its band nis_low..nis_high, reason.")
      .def("save", &FilterBinding::save, "A binary snapshot (bytes) of the whole filter, to resume it later.")
      .def("restore", &FilterBinding::restore, py::arg("scenario"), py::arg("snapshot"),
           "Replace this filter by the one saved in `snapshot` (bytes of save()) with the scenario's filter "
           "settings; it continues bit-identically. Raises ValueError on a snapshot that does not match.")
      .def("covariance", &FilterBinding::covariance, "P (21,21) of the error state, SI, order state_names.")
      .def("stats", &FilterBinding::stats,
           "Counters of the run: samples, propagations, zupt_accepted / rejected (gate) / skipped (ramp kinks), "
           "health_failures, the last ZUPT (t s, NIS, innovation m/s) and the innovation log-likelihood.")
      .def("nav_state", &FilterBinding::nav_state,
           "The filter's navigation state: t s, q_s_n (4,) wxyz s -> ENU, v_n (3,) m/s, lat_rad, lon_rad, height_m.")
      .def_property_readonly("prior", &FilterBinding::prior, "the scenario's prior calibration (a copy)")
      .def_property_readonly("health_message", &FilterBinding::health_message,
                             "the last failed covariance health check, empty when none failed")
      .def_property_readonly_static("state_names", [](const py::object&) { return state_names(); },
                                    "names of the 21 error states, layout order");
}

}  // namespace rins::python
