// rins.Scenario, rins.load_scenario, rins.parse_scenario: config::Scenario and its loader.

#include <cmath>

#include "convert.hpp"

namespace rins::python {
namespace {

/// A setter that refuses a value that is not a finite number > 0.
template <class Get>
auto positive(Get get, const char* name) {
  return [get, name](config::Scenario& s, double v) {
    if (!std::isfinite(v) || v <= 0.0) throw py::value_error(std::string(name) + " must be a finite number > 0");
    get(s) = v;
  };
}

}  // namespace

void bind_scenario(py::module_& m) {
  using config::Scenario;
  py::class_<Scenario>(m, "Scenario",
                       "Everything a run needs (a scenario YAML file, validated, in SI units): the simulated "
                       "truth, the prior calibration, the navigation and filter settings. Edit the fields, then "
                       "hand it to Simulator, CalibrationFilter or smooth.")
      .def(py::init<>(), "The built-in defaults (no file).")
      .def(py::init<const Scenario&>(), py::arg("other"), "A copy.")
      .def("__copy__", [](const Scenario& s) { return Scenario(s); })
      .def("__deepcopy__", [](const Scenario& s, const py::dict&) { return Scenario(s); }, py::arg("memo"))
      .def_readwrite("name", &Scenario::name)
      .def_readwrite("description", &Scenario::description)
      .def_readonly("source_path", &Scenario::source_path, "the file it was loaded from (empty if none)")
      .def_property(
          "duration_s", [](const Scenario& s) { return s.sim.duration_s; },
          positive([](Scenario& s) -> double& { return s.sim.duration_s; }, "duration_s"),
          "simulated duration, s (run.duration_s)")
      .def_property(
          "rate_hz", [](const Scenario& s) { return s.sim.rate_hz; },
          positive([](Scenario& s) -> double& { return s.sim.rate_hz; }, "rate_hz"),
          "sample rate of the IMU, Hz (run.rate_hz)")
      .def_property(
          "seed", [](const Scenario& s) { return s.sim.seed; },
          [](Scenario& s, std::uint64_t v) { s.sim.seed = v; }, "random seed of the simulation (run.seed)")
      .def_property_readonly(
          "site",
          [](const Scenario& s) {
            py::dict d;
            d["lat_rad"] = s.sim.site.position.lat_rad;
            d["lon_rad"] = s.sim.site.position.lon_rad;
            d["height_m"] = s.sim.site.position.height_m;
            d["heading_rad"] = s.sim.site.heading_rad;
            d["pitch_rad"] = s.sim.site.pitch_rad;
            d["roll_rad"] = s.sim.site.roll_rad;
            return d;
          },
          "surveyed position of the rotation centre O (WGS84, rad, m) and base attitude (rad), a copy")
      .def_property_readonly(
          "prior", [](const Scenario& s) { return parameters_dict(s.prior); },
          "the calibration compensated beforehand (see CalibrationFilter.estimate for the keys), a copy")
      .def_property_readonly(
          "truth", [](const Scenario& s) { return parameters_dict(s.sim.truth); },
          "the simulated sensor parameters (same keys as prior), a copy")
      .def_property(
          "zupt_sigma_m_s", [](const Scenario& s) { return s.filter.zupt_sigma_m_s; },
          positive([](Scenario& s) -> double& { return s.filter.zupt_sigma_m_s; }, "zupt_sigma_m_s"),
          "sigma of each ZUPT velocity component, m/s (filter.zupt_sigma_m_s)")
      .def("to_yaml", [](const Scenario& s) { return config::to_yaml(s); },
           "The resolved scenario (every key, defaults filled in, in the file's units) as YAML text.")
      .def("write_resolved", [](const Scenario& s, const std::string& path) { config::write_resolved(s, path); },
           py::arg("path"), "Write to_yaml() to a file.")
      .def("__repr__", [](const Scenario& s) {
        return "<rins.Scenario '" + s.name + "'" + (s.source_path.empty() ? "" : " from " + s.source_path) + ">";
      });

  m.def("load_scenario", &config::load_scenario, py::arg("path"),
        "Load and validate a scenario YAML file. Raises ValueError with the file, key and line of a problem.");
  m.def("parse_scenario", &config::parse_scenario, py::arg("text"), py::arg("origin") = "<string>",
        "Parse a scenario from YAML text; `origin` names it in error messages. Raises ValueError.");
}

}  // namespace rins::python
