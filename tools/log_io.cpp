#include "tools/log_io.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include "nav/alignment.hpp"
#include "rotation/encoder.hpp"
#include "models/units.hpp"
#include "tools/finite.hpp"

namespace rins::tools {
namespace {


constexpr std::array<std::string_view, 9> kImuColumns = {"t",      "dtheta_x", "dtheta_y", "dtheta_z", "dvel_x",
                                                         "dvel_y", "dvel_z",   "enc_x",    "enc_z"};

constexpr std::array<std::string_view, 19> kTruthColumns = {
    "t",           "q_w",         "q_x",          "q_y",          "q_z",         "v_e",     "v_n",
    "v_u",         "lat_deg",     "lon_deg",      "h_m",          "theta_x",     "theta_z", "gyro_bias_x",
    "gyro_bias_y", "gyro_bias_z", "accel_bias_x", "accel_bias_y", "accel_bias_z"};

constexpr std::array<std::string_view, 20> kNavColumns = {
    "t",   "q_w",          "q_x",          "q_y",          "q_z",  "v_e",  "v_n",  "v_u",  "lat_deg", "lon_deg",
    "h_m", "phi_e_arcsec", "phi_n_arcsec", "phi_u_arcsec", "dv_e", "dv_n", "dv_u", "dp_e", "dp_n",    "dp_u"};
constexpr std::size_t kNavStateColumns = 11;

std::vector<std::string> names(std::span<const std::string_view> a, std::span<const std::string> b = {}) {
  std::vector<std::string> out(a.begin(), a.end());
  out.insert(out.end(), b.begin(), b.end());
  return out;
}

/// Writes t, q_w..q_z, v, lat_deg, lon_deg, h_m (the 11 leading columns of truth and nav) to `row`.
void put_state(double* row, double t, const Eigen::Quaterniond& q, const Eigen::Vector3d& v,
               const models::Geodetic& p) {
  row[0] = t;
  row[1] = q.w();
  row[2] = q.x();
  row[3] = q.y();
  row[4] = q.z();
  row[5] = v.x();
  row[6] = v.y();
  row[7] = v.z();
  row[8] = p.lat_rad / units::kDegToRad;
  row[9] = p.lon_rad / units::kDegToRad;
  row[10] = p.height_m;
}

void put3(double* row, const Eigen::Vector3d& v) {
  row[0] = v.x();
  row[1] = v.y();
  row[2] = v.z();
}

/// An error vector, scaled; + 0.0 turns −0 into 0 (no "-0" in the files).
void put_error(double* row, const Eigen::Vector3d& e, double scale = 1.0) {
  for (int i = 0; i < 3; ++i) row[i] = e[i] * scale + 0.0;
}

Eigen::Vector3d get3(const double* row) { return {row[0], row[1], row[2]}; }

template <class Reader, class Record>
std::vector<Record> read_all(const std::string& path, CsvReaderOptions options) {
  Reader reader(path, options);
  std::vector<Record> out;
  Record r;
  while (reader.next(r)) out.push_back(r);
  return out;
}

}  // namespace

std::span<const std::string_view> nav_columns(bool with_errors) {
  return std::span<const std::string_view>(kNavColumns).first(with_errors ? kNavColumns.size() : kNavStateColumns);
}

// ---- IMU log --------------------------------------------------------------------------------

ImuLogReader::ImuLogReader(const std::string& path, CsvReaderOptions options)
    : csv_(path, kImuColumns, /*allow_extra=*/true, options) {}

bool ImuLogReader::next(models::ImuSample& s) {
  if (!csv_.next(row_)) return false;
  s.t = row_[0];
  s.dtheta = get3(&row_[1]);
  s.dvel = get3(&row_[4]);
  s.enc_x = row_[7];
  s.enc_z = row_[8];
  if (rows_++ > 0) check_plausible(s);  // the first row is t0: its increments are not used
  t_prev_ = s.t;
  enc_x_prev_ = s.enc_x;
  enc_z_prev_ = s.enc_z;
  return true;
}

void ImuLogReader::check_plausible(const models::ImuSample& s) const {
  const double dt = s.t - t_prev_;  // > 0: the CSV reader checked that time increases
  const auto fail = [&](std::size_t column, const char* what, double value, const char* unit, double limit,
                        const char* option) {
    csv_.fail("column '" + std::string(kImuColumns[column]) + "': " + what + " " + format_double(value) + " " + unit +
              " is beyond the plausible " + format_double(limit) + " " + unit + " (" + option + ")");
  };
  const CsvReaderOptions& options = csv_.options();
  const double max_rate = options.max_rate_deg_s * units::kDegToRad;
  if (max_rate > 0.0) {
    for (int i = 0; i < 3; ++i)
      if (std::abs(s.dtheta[i]) > max_rate * dt)
        fail(1 + i, "mean angular rate", std::abs(s.dtheta[i]) / dt * units::kRadToDeg, "deg/s",
             options.max_rate_deg_s, "--max-rate-deg-s");
    const double steps[2] = {rotation::wrap_pi(s.enc_x - enc_x_prev_), rotation::wrap_pi(s.enc_z - enc_z_prev_)};
    for (int i = 0; i < 2; ++i)
      if (std::abs(steps[i]) > max_rate * dt)
        fail(7 + i, "encoder rate", std::abs(steps[i]) / dt * units::kRadToDeg, "deg/s", options.max_rate_deg_s,
             "--max-rate-deg-s");
  }
  const double max_force = options.max_specific_force_g * units::kStandardGravity;
  if (max_force > 0.0)
    for (int i = 0; i < 3; ++i)
      if (std::abs(s.dvel[i]) > max_force * dt)
        fail(4 + i, "mean specific force", std::abs(s.dvel[i]) / dt / units::kStandardGravity, "g",
             options.max_specific_force_g, "--max-specific-force-g");
}

std::span<const std::string> ImuLogReader::extra_columns() const {
  return std::span<const std::string>(csv_.columns()).subspan(kImuColumns.size());
}

std::span<const double> ImuLogReader::extra_values() const {
  if (row_.size() < kImuColumns.size()) return {};
  return std::span<const double>(row_).subspan(kImuColumns.size());
}

std::vector<models::ImuSample> read_imu_log(const std::string& path, CsvReaderOptions options) {
  return read_all<ImuLogReader, models::ImuSample>(path, options);
}

ImuLogWriter::ImuLogWriter(const std::string& path, std::span<const std::string> extra_columns)
    : csv_(path, names(kImuColumns, extra_columns)), row_(csv_.num_columns()) {}

void ImuLogWriter::write(const models::ImuSample& s, std::span<const double> extra) {
  if (extra.size() != row_.size() - kImuColumns.size())
    throw std::logic_error(csv_.path() + ": " + std::to_string(extra.size()) + " extra values for " +
                           std::to_string(row_.size() - kImuColumns.size()) + " extra columns");
  row_[0] = s.t;
  put3(&row_[1], s.dtheta);
  put3(&row_[4], s.dvel);
  row_[7] = s.enc_x;
  row_[8] = s.enc_z;
  std::copy(extra.begin(), extra.end(), row_.begin() + kImuColumns.size());
  csv_.write_row(row_);
}

void write_imu_log(const std::string& path, std::span<const models::ImuSample> samples) {
  ImuLogWriter w(path);
  for (const auto& s : samples) w.write(s);
  w.close();
}

// ---- truth ----------------------------------------------------------------------------------

TruthReader::TruthReader(const std::string& path, CsvReaderOptions options)
    : csv_(path, kTruthColumns, /*allow_extra=*/true, options) {}

bool TruthReader::next(models::TruthState& x) {
  if (!csv_.next(row_)) return false;
  const double* r = row_.data();
  x = models::TruthState{};
  x.t = r[0];
  x.q_s_n = Eigen::Quaterniond(r[1], r[2], r[3], r[4]);
  x.v_n = get3(r + 5);
  x.position.lat_rad = r[8] * units::kDegToRad;
  x.position.lon_rad = r[9] * units::kDegToRad;
  x.position.height_m = r[10];
  x.gimbal.theta_x = r[11];
  x.gimbal.theta_z = r[12];
  x.gyro_bias_s = get3(r + 13);
  x.accel_bias_s = get3(r + 16);
  check_plausible(x);
  return true;
}

void TruthReader::check_plausible(const models::TruthState& x) const {
  const auto fail = [&](std::size_t column, const std::string& why) {
    csv_.fail("column '" + std::string(kTruthColumns[column]) + "': " + why);
  };
  const double norm = std::sqrt(x.q_s_n.coeffs().squaredNorm());
  if (!(std::abs(norm - 1.0) <= kTruthQuaternionTolerance))
    fail(1, "q = (q_w, q_x, q_y, q_z) is not a unit quaternion (|q| = " + format_double(norm) + ")");
  if (!(std::abs(row_[8]) <= 90.0)) fail(8, "latitude " + format_double(row_[8]) + " deg is not within +-90 deg");
  if (!(std::abs(x.position.height_m) <= kTruthMaxHeightM))
    fail(10, "height " + format_double(x.position.height_m) + " m is beyond the plausible +-" +
                 format_double(kTruthMaxHeightM) + " m");
  if (const double speed = x.v_n.norm(); !(speed <= kMaxSpeedAtRestMs))
    fail(5, "speed " + format_double(speed) + " m/s is beyond the " + format_double(kMaxSpeedAtRestMs) +
                " m/s a base at rest can reach");
  const CsvReaderOptions& options = csv_.options();
  const double max_rate = options.max_rate_deg_s * units::kDegToRad;
  const double max_force = options.max_specific_force_g * units::kStandardGravity;
  for (int i = 0; i < 3; ++i) {
    if (max_rate > 0.0 && std::abs(x.gyro_bias_s[i]) > max_rate)
      fail(13 + static_cast<std::size_t>(i), "gyro drift " + format_double(x.gyro_bias_s[i] * units::kRadToDeg) +
                                                 " deg/s is beyond the plausible " +
                                                 format_double(options.max_rate_deg_s) + " deg/s (--max-rate-deg-s)");
    if (max_force > 0.0 && std::abs(x.accel_bias_s[i]) > max_force)
      fail(16 + static_cast<std::size_t>(i),
           "accelerometer bias " + format_double(x.accel_bias_s[i] / units::kStandardGravity) +
               " g is beyond the plausible " + format_double(options.max_specific_force_g) +
               " g (--max-specific-force-g)");
  }
}

std::vector<models::TruthState> read_truth(const std::string& path, CsvReaderOptions options) {
  return read_all<TruthReader, models::TruthState>(path, options);
}

TruthWriter::TruthWriter(const std::string& path) : csv_(path, names(kTruthColumns)) {}

void TruthWriter::write(const models::TruthState& x) {
  std::array<double, kTruthColumns.size()> row{};
  put_state(row.data(), x.t, x.q_s_n, x.v_n, x.position);
  row[11] = x.gimbal.theta_x;
  row[12] = x.gimbal.theta_z;
  put3(&row[13], x.gyro_bias_s);
  put3(&row[16], x.accel_bias_s);
  csv_.write_row(row);
}

// ---- navigation solution --------------------------------------------------------------------

NavErrors nav_errors(const nav::NavState& nav, const models::TruthState& truth) {
  NavErrors e;
  e.phi_n = nav::attitude_error(nav.q_s_n, truth.q_s_n);
  e.dv_n = nav.v_n - truth.v_n;
  e.dp_n = models::position_difference_enu(nav.position, truth.position);
  return e;
}

NavWriter::NavWriter(const std::string& path, bool with_errors)
    : csv_(path, names(nav_columns(with_errors))), with_errors_(with_errors) {}

void NavWriter::write(const nav::NavState& s, const models::TruthState* truth) {
  std::array<double, kNavColumns.size()> row{};
  put_state(row.data(), s.t, s.q_s_n, s.v_n, s.position);
  if (with_errors_) {
    if (truth == nullptr) throw std::logic_error(csv_.path() + ": the error columns need the truth");
    errors_ = nav_errors(s, *truth);
    put_error(&row[11], errors_.phi_n, 1.0 / units::kArcsecToRad);
    put_error(&row[14], errors_.dv_n);
    put_error(&row[17], errors_.dp_n);
  }
  csv_.write_row(std::span<const double>(row).first(csv_.num_columns()));
}

}  // namespace rins::tools
