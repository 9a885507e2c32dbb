// The Python module `rins`: the scenario loader, the truth simulator, the online calibration
// filter and the offline smoother of the engine, for analysis in numpy. SI units throughout.

#include <string_view>

#include "convert.hpp"
#include "filter/state_layout.hpp"
#include "tools/csv.hpp"

namespace rins::python {

py::array_t<double> take_array(std::vector<double>&& values, std::size_t rows, std::size_t cols) {
  auto* owned = new std::vector<double>(std::move(values));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(rows)};
  if (cols > 0) shape.push_back(static_cast<py::ssize_t>(cols));
  return py::array_t<double>(shape, owned->data(), free_when_done);
}

py::dict parameters_dict(const models::ImuParameters& p) {
  Eigen::Matrix3d lever;
  for (int i = 0; i < 3; ++i) lever.row(i) = p.lever_arm[static_cast<std::size_t>(i)].transpose();
  py::dict d;
  d["gyro_bias"] = p.gyro_bias;
  d["gyro_scale_misalignment"] = p.gyro_scale_misalignment;
  d["accel_bias"] = p.accel_bias;
  d["accel_scale"] = p.accel_scale;
  d["beta_ax"] = p.install.beta_ax;
  d["beta_ay"] = p.install.beta_ay;
  d["alpha_ax"] = p.install.alpha_ax;
  d["alpha_ay"] = p.install.alpha_ay;
  d["delta_azx"] = p.install.delta_azx;
  d["delta_azy"] = p.install.delta_azy;
  d["lever_arm"] = lever;
  return d;
}

py::dict nav_state_dict(const nav::NavState& x) {
  py::dict d;
  d["t"] = x.t;
  d["q_s_n"] = Eigen::Vector4d(x.q_s_n.w(), x.q_s_n.x(), x.q_s_n.y(), x.q_s_n.z());
  d["v_n"] = x.v_n;
  d["lat_rad"] = x.position.lat_rad;
  d["lon_rad"] = x.position.lon_rad;
  d["height_m"] = x.position.height_m;
  return d;
}

void check_shape(const DoubleArray& a, const char* what, std::size_t n, std::size_t cols) {
  const bool ok = cols == 0 ? a.ndim() == 1 && static_cast<std::size_t>(a.shape(0)) == n
                            : a.ndim() == 2 && static_cast<std::size_t>(a.shape(0)) == n &&
                                  static_cast<std::size_t>(a.shape(1)) == cols;
  if (ok) return;
  std::string shape = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) shape += (k > 0 ? ", " : "") + std::to_string(a.shape(k));
  shape += a.ndim() == 1 ? ",)" : ")";
  throw py::value_error(std::string(what) + " must have shape (" + std::to_string(n) +
                        (cols == 0 ? ",)" : ", " + std::to_string(cols) + ")") + ", not " + shape);
}

models::ImuSample sample_at(const double* t, const double* dtheta, const double* dvel, const double* enc,
                            std::size_t i) {
  models::ImuSample s;
  s.t = t[i];
  s.dtheta = Eigen::Vector3d(dtheta[3 * i], dtheta[3 * i + 1], dtheta[3 * i + 2]);
  s.dvel = Eigen::Vector3d(dvel[3 * i], dvel[3 * i + 1], dvel[3 * i + 2]);
  s.enc_x = enc[2 * i];
  s.enc_z = enc[2 * i + 1];
  return s;
}

namespace {

void bind_sample(py::module_& m) {
  py::class_<models::ImuSample>(m, "ImuSample",
                                "One raw record: angle and velocity increments over (t - dt, t] in the sensor "
                                "frame s, and the two gimbal encoder angles at t.")
      .def(py::init([](double t, const Eigen::Vector3d& dtheta, const Eigen::Vector3d& dvel,
                       const Eigen::Vector2d& enc) {
             return models::ImuSample{t, dtheta, dvel, enc.x(), enc.y()};
           }),
           py::arg("t"), py::arg("dtheta") = Eigen::Vector3d::Zero(), py::arg("dvel") = Eigen::Vector3d::Zero(),
           py::arg("enc") = Eigen::Vector2d::Zero(),
           "t: s; dtheta: (3,) rad, frame s; dvel: (3,) m/s, frame s; enc: (2,) gimbal angles (x, z), rad")
      .def_static(
          "from_log",
          [](const py::dict& log, std::size_t row) {
            const auto t = log["t"].cast<DoubleArray>();
            const auto dtheta = log["dtheta"].cast<DoubleArray>();
            const auto dvel = log["dvel"].cast<DoubleArray>();
            const auto enc = log["enc"].cast<DoubleArray>();
            const auto n = static_cast<std::size_t>(t.size());
            check_shape(t, "t", n, 0);
            check_shape(dtheta, "dtheta", n, 3);
            check_shape(dvel, "dvel", n, 3);
            check_shape(enc, "enc", n, 2);
            if (row >= n) throw py::index_error("row " + std::to_string(row) + " of a log of " + std::to_string(n));
            return sample_at(t.data(), dtheta.data(), dvel.data(), enc.data(), row);
          },
          py::arg("log"), py::arg("row") = 0,
          "The sample at `row` of a log dict with keys t, dtheta, dvel, enc (as Simulator.simulate() returns); "
          "row 0 is the initial epoch t0.")
      .def_readwrite("t", &models::ImuSample::t, "s")
      .def_readwrite("dtheta", &models::ImuSample::dtheta, "angle increment, (3,) rad, frame s")
      .def_readwrite("dvel", &models::ImuSample::dvel, "velocity increment (specific force), (3,) m/s, frame s")
      .def_readwrite("enc_x", &models::ImuSample::enc_x, "X gimbal angle, rad, wrapped to (-pi, pi]")
      .def_readwrite("enc_z", &models::ImuSample::enc_z, "Z gimbal angle, rad, wrapped to (-pi, pi]")
      .def("__repr__", [](const models::ImuSample& s) {
        return "ImuSample(t=" + tools::format_double(s.t) + ", enc=(" + tools::format_double(s.enc_x) + ", " +
               tools::format_double(s.enc_z) + "))";
      });
}

}  // namespace
}  // namespace rins::python

PYBIND11_MODULE(rins, m) {
  namespace py = pybind11;
  using namespace rins::python;
  m.doc() =
      "rins: dual-axis rotational INS calibration (error-state EKF with ZUPTs).\n\n"
      "load_scenario / parse_scenario -> Scenario; Simulator(scenario).simulate() -> dict of numpy arrays; "
      "CalibrationFilter(scenario, first_sample).push(t, dtheta, dvel, enc); smooth(scenario, ...).\n"
      "SI units (s, rad, rad/s, m, m/s, m/s^2); vectors of the IMU in the sensor frame s, navigation "
      "quantities in the local ENU frame n; quaternions (w, x, y, z).";
  m.attr("__version__") = RINS_VERSION;

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const rins::config::ConfigError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const rins::tools::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  using L = rins::filter::DefaultLayout;
  py::list names, cal_names;
  for (std::size_t i = 0; i < L::state_names.size(); ++i) {
    names.append(py::str(std::string(L::state_names[i])));
    if (static_cast<int>(i) >= L::kNav) cal_names.append(py::str(std::string(L::state_names[i])));
  }
  m.attr("state_names") = names;
  m.attr("calibration_state_names") = cal_names;

  bind_sample(m);
  bind_scenario(m);
  bind_simulator(m);
  bind_filter(m);
  bind_smoother(m);
}
