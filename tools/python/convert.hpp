#pragma once
// Shared pieces of the Python module: conversions of the engine's structs to Python objects
// (numpy arrays, dicts) and the registration functions of each subject. Thin: no computation.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstddef>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "models/imu_model.hpp"
#include "models/imu_sample.hpp"
#include "nav/strapdown.hpp"

namespace rins::python {

namespace py = pybind11;

/// A C-contiguous float64 array (converted from any number sequence when needed).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// Moves `values` (row-major, `rows` × `cols`; cols 0 = one dimension) into a numpy array
/// without a copy.
py::array_t<double> take_array(std::vector<double>&& values, std::size_t rows, std::size_t cols);

/// ImuParameters as a dict: gyro_bias (3,) rad/s, gyro_scale_misalignment (3,3), accel_bias (3,)
/// m/s², accel_scale (3,) dimensionless, the six installation angles (rad), lever_arm (3,3) m (row i: accelerometer x, y, z in s).
py::dict parameters_dict(const models::ImuParameters& p);
/// NavState as a dict: t s, q_s_n (4,) wxyz, v_n (3,) ENU m/s, lat_rad, lon_rad, height_m.
py::dict nav_state_dict(const nav::NavState& x);

/// Checks `a` is (n,) for cols 0 or (n, cols), else raises ValueError naming `what`.
void check_shape(const DoubleArray& a, const char* what, std::size_t n, std::size_t cols);
/// The sample of row `i` of the arrays (already checked).
models::ImuSample sample_at(const double* t, const double* dtheta, const double* dvel, const double* enc,
                            std::size_t i);

void bind_scenario(py::module_& m);
void bind_simulator(py::module_& m);
void bind_filter(py::module_& m);
void bind_smoother(py::module_& m);

}  // namespace rins::python
