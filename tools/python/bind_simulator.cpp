// rins.Simulator: the truth simulator, a whole run at once into numpy arrays.

#include "convert.hpp"
#include "models/simulator.hpp"

namespace rins::python {
namespace {

/// The run of a scenario, one row per epoch (t0 first), as flat row-major buffers.
struct Run {
  std::size_t rows = 0;
  std::vector<double> t, dtheta, dvel, enc, q_s_n, v_n, lat, lon, height, gimbal, gyro_bias, accel_bias;

  void add(const models::ImuSample& s, const models::TruthState& x) {
    t.push_back(s.t);
    dtheta.insert(dtheta.end(), s.dtheta.data(), s.dtheta.data() + 3);
    dvel.insert(dvel.end(), s.dvel.data(), s.dvel.data() + 3);
    enc.insert(enc.end(), {s.enc_x, s.enc_z});
    q_s_n.insert(q_s_n.end(), {x.q_s_n.w(), x.q_s_n.x(), x.q_s_n.y(), x.q_s_n.z()});
    v_n.insert(v_n.end(), x.v_n.data(), x.v_n.data() + 3);
    lat.push_back(x.position.lat_rad);
    lon.push_back(x.position.lon_rad);
    height.push_back(x.position.height_m);
    gimbal.insert(gimbal.end(), {x.gimbal.theta_x, x.gimbal.theta_z});
    gyro_bias.insert(gyro_bias.end(), x.gyro_bias_s.data(), x.gyro_bias_s.data() + 3);
    accel_bias.insert(accel_bias.end(), x.accel_bias_s.data(), x.accel_bias_s.data() + 3);
    ++rows;
  }
};

class SimulatorBinding {
 public:
  explicit SimulatorBinding(const config::Scenario& scenario) : cfg_(scenario.sim), check_(cfg_) {}

  py::dict simulate() const {
    Run run;
    {
      py::gil_scoped_release release;
      models::Simulator sim(cfg_);  // a fresh one: every call gives the same run
      run.add(sim.initial_sample(), sim.initial_truth());
      models::ImuSample sample;
      models::TruthState truth;
      while (sim.next(sample, truth)) run.add(sample, truth);
    }
    const std::size_t n = run.rows;
    py::dict d;
    d["t"] = take_array(std::move(run.t), n, 0);
    d["dtheta"] = take_array(std::move(run.dtheta), n, 3);
    d["dvel"] = take_array(std::move(run.dvel), n, 3);
    d["enc"] = take_array(std::move(run.enc), n, 2);
    d["q_s_n"] = take_array(std::move(run.q_s_n), n, 4);
    d["v_n"] = take_array(std::move(run.v_n), n, 3);
    d["lat_rad"] = take_array(std::move(run.lat), n, 0);
    d["lon_rad"] = take_array(std::move(run.lon), n, 0);
    d["height_m"] = take_array(std::move(run.height), n, 0);
    d["gimbal"] = take_array(std::move(run.gimbal), n, 2);
    d["gyro_bias"] = take_array(std::move(run.gyro_bias), n, 3);
    d["accel_bias"] = take_array(std::move(run.accel_bias), n, 3);
    return d;
  }

  std::size_t num_samples() const { return check_.num_samples(); }
  double dt() const { return check_.dt(); }
  models::ImuSample initial_sample() const { return check_.initial_sample(); }

 private:
  models::SimulatorConfig cfg_;
  models::Simulator check_;  // validates the configuration at construction; gives the run's figures
};

}  // namespace

void bind_simulator(py::module_& m) {
  py::class_<SimulatorBinding>(m, "Simulator",
                               "Truth simulator of the scenario: a dual-axis RINS on a stationary base, IMU "
                               "increments and encoder angles with the true state.")
      .def(py::init<const config::Scenario&>(), py::arg("scenario"),
           "Raises ValueError on an impossible configuration.")
      .def("simulate", &SimulatorBinding::simulate,
           "The whole run (the same on every call), N = num_samples + 1 rows, row 0 the initial epoch t0 "
           "(zero increments), as the log `rins simulate` writes. Returns a dict of numpy arrays:\n"
           "  t (N,) s; dtheta (N,3) rad and dvel (N,3) m/s: increments over (t - dt, t], frame s;\n"
           "  enc (N,2) encoder angles (x, z), rad;\n"
           "truth: q_s_n (N,4) attitude s -> n (ENU), w x y z; v_n (N,3) velocity of O, ENU, m/s;\n"
           "  lat_rad, lon_rad, height_m (N,) position of O (WGS84); gimbal (N,2) true gimbal angles (x, z), rad;\n"
           "  gyro_bias (N,3) rad/s and accel_bias (N,3) m/s^2: total drift and bias over the interval, frame s.")
      .def_property_readonly("num_samples", &SimulatorBinding::num_samples,
                             "intervals of the run (the log has one row more: t0)")
      .def_property_readonly("dt", &SimulatorBinding::dt, "sample interval, s")
      .def_property_readonly("initial_sample", &SimulatorBinding::initial_sample, "the initial epoch t0");
}

}  // namespace rins::python
