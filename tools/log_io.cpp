#include "tools/log_io.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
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

/// Writes t, dtheta, dvel, enc_x, enc_z (the 9 leading columns of an IMU log) to `row`.
void put_imu(double* row, const models::ImuSample& s) {
  row[0] = s.t;
  row[1] = s.dtheta.x(), row[2] = s.dtheta.y(), row[3] = s.dtheta.z();
  row[4] = s.dvel.x(), row[5] = s.dvel.y(), row[6] = s.dvel.z();
  row[7] = s.enc_x;
  row[8] = s.enc_z;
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

namespace {

constexpr std::array<std::string_view, 5> kLogFormatNames = {"rins-csv", "rins-bin", "kf-gins", "psins", "csv-map"};
constexpr std::array<std::string_view, 7> kKfGinsColumns = {"gps_seconds", "dtheta_x", "dtheta_y", "dtheta_z",
                                                            "dvel_x",      "dvel_y",   "dvel_z"};
constexpr std::array<std::string_view, 7> kPsinsColumns = {"wm_x", "wm_y", "wm_z", "vm_x", "vm_y", "vm_z", "t"};

std::vector<std::string> strings(std::span<const std::string_view> a) { return {a.begin(), a.end()}; }

}  // namespace

std::string_view log_format_name(LogFormat f) { return kLogFormatNames[static_cast<std::size_t>(f)]; }
std::span<const std::string_view> log_format_names() { return kLogFormatNames; }

LogFormat parse_log_format(std::string_view name) {
  for (std::size_t i = 0; i < kLogFormatNames.size(); ++i)
    if (kLogFormatNames[i] == name) return static_cast<LogFormat>(i);
  std::string allowed;
  for (const auto n : kLogFormatNames) allowed += (allowed.empty() ? "" : ", ") + std::string(n);
  throw InputError("unknown log format '" + std::string(name) + "' (one of: " + allowed + ")");
}

ImuLogReader::ImuLogReader(const std::string& path, CsvReaderOptions options)
    : ImuLogReader(path, LogFormatSpec{}, options) {}

ImuLogReader::ImuLogReader(const std::string& path, const LogFormatSpec& spec, CsvReaderOptions options)
    : format_(spec.format) {
  for (std::size_t i = 0; i < kImuColumns.size(); ++i) names_[i] = kImuColumns[i];
  if (format_ == LogFormat::RinsBin) {
    bin_ = std::make_unique<BinLogReader>(path, kImuColumns, options);
    for (std::size_t i = kImuColumns.size(); i < bin_->columns().size(); ++i) {
      extra_index_.push_back(i);
      extra_names_.push_back(bin_->columns()[i]);
    }
  } else {
    open_text(path, spec, options);
  }
  extra_values_.resize(extra_index_.size());
}

void ImuLogReader::open_text(const std::string& path, const LogFormatSpec& spec, CsvReaderOptions options) {
  const auto fixed_imu = [&](std::span<const std::string_view> columns, const config::AxisMap& axes,
                             std::size_t time_index, std::size_t gyro0, std::size_t accel0) {
    CsvLayout layout;
    layout.header = false;
    layout.whitespace = true;
    layout.names = strings(columns);
    csv_ = std::make_unique<CsvReader>(path, layout, options);
    csv_->set_time_column(time_index);
    time_index_ = time_index;
    for (int i = 0; i < 3; ++i) {
      gyro_index_[i] = gyro0 + static_cast<std::size_t>(axes.index[i]);
      accel_index_[i] = accel0 + static_cast<std::size_t>(axes.index[i]);
      axis_sign_[i] = axes.sign[i];
    }
    enc_index_[0] = enc_index_[1] = -1;
  };
  switch (format_) {
    case LogFormat::RinsCsv:
      csv_ = std::make_unique<CsvReader>(path, kImuColumns, /*allow_extra=*/true, options);
      for (std::size_t i = kImuColumns.size(); i < csv_->columns().size(); ++i) extra_index_.push_back(i);
      break;
    case LogFormat::KfGins: {  // FRD (x forward, y right, z down) to s (right, forward, up)
      config::AxisMap frd;
      frd.index[0] = 1, frd.index[1] = 0, frd.index[2] = 2;
      frd.sign[2] = -1.0;
      fixed_imu(kKfGinsColumns, frd, 0, 1, 4);
      break;
    }
    case LogFormat::Psins:  // right-forward-up = s
      fixed_imu(kPsinsColumns, config::AxisMap{}, 6, 0, 3);
      break;
    case LogFormat::CsvMap: {
      const config::LogMapping& m = spec.map;
      CsvLayout layout;  // a header, any columns
      csv_ = std::make_unique<CsvReader>(path, layout, options);
      const auto& columns = csv_->columns();
      std::vector<bool> used(columns.size(), false);
      const auto find = [&](const std::string& name, const char* key) {
        const auto it = std::find(columns.begin(), columns.end(), name);
        if (it == columns.end())
          csv_->fail_at(1, "missing column '" + name + "' (named by log." + key + " of the scenario)");
        const auto i = static_cast<std::size_t>(it - columns.begin());
        used[i] = true;
        return i;
      };
      const auto axes = config::parse_axes(m.axes);
      if (!axes) throw InputError("log.axes of the scenario is not a proper rotation");
      time_index_ = find(m.time, "time");
      time_scale_ = config::time_unit_s(m.time_unit);
      time_offset_ = m.time_offset_s;
      csv_->set_time_column(time_index_, time_scale_, time_offset_);
      std::size_t g[3], a[3];
      for (int i = 0; i < 3; ++i) {
        g[i] = find(m.gyro[static_cast<std::size_t>(i)], "gyro");
        a[i] = find(m.accel[static_cast<std::size_t>(i)], "accel");
      }
      for (int i = 0; i < 3; ++i) {
        gyro_index_[i] = g[axes->index[i]];
        accel_index_[i] = a[axes->index[i]];
        axis_sign_[i] = axes->sign[i];
      }
      rates_ = m.kind == config::LogMapping::Kind::Rates;
      gyro_scale_ = config::angle_unit_rad(m.gyro_unit);
      accel_scale_ = config::accel_unit_si(m.accel_unit);
      if (m.encoders.size() == 2) {
        enc_index_[0] = static_cast<int>(find(m.encoders[0], "encoders"));
        enc_index_[1] = static_cast<int>(find(m.encoders[1], "encoders"));
        enc_sign_[0] = axes->sign[0];  // θx about s x = sign · log x; θz likewise about z
        enc_sign_[1] = axes->sign[2];
        enc_scale_ = config::angle_unit_rad(m.encoder_unit);
      } else {
        enc_index_[0] = enc_index_[1] = -1;
      }
      for (std::size_t i = 0; i < columns.size(); ++i)
        if (!used[i]) extra_index_.push_back(i);
      break;
    }
    case LogFormat::RinsBin:
      break;
  }
  const auto& columns = csv_->columns();
  names_[0] = columns[time_index_];
  for (int i = 0; i < 3; ++i) {
    names_[1 + i] = columns[gyro_index_[i]];
    names_[4 + i] = columns[accel_index_[i]];
  }
  for (int i = 0; i < 2; ++i) names_[7 + i] = enc_index_[i] < 0 ? "(fixed IMU)" : columns[static_cast<std::size_t>(enc_index_[i])];
  for (const std::size_t i : extra_index_) extra_names_.push_back(columns[i]);
}

const CsvReader& ImuLogReader::csv() const {
  if (!csv_) throw std::logic_error("ImuLogReader::csv(): a rins-bin log has no text reader");
  return *csv_;
}

const std::string& ImuLogReader::path() const { return csv_ ? csv_->path() : bin_->path(); }

std::string ImuLogReader::location() const { return location(place()); }

void ImuLogReader::fail(const std::string& reason) const { fail(place(), reason); }

LogPlace ImuLogReader::place() const {
  return csv_ ? LogPlace{csv_->line(), 0} : LogPlace{bin_->offset(), bin_->records()};
}

std::string ImuLogReader::location(const LogPlace& p) const {
  return csv_ ? shown_path(csv_->path()) + ":" + std::to_string(p.at)
              : shown_path(bin_->path()) + ":offset " + std::to_string(p.at);
}

void ImuLogReader::fail(const LogPlace& p, const std::string& reason) const {
  if (csv_) csv_->fail_at(p.at, reason);
  bin_->fail_record(p.at, p.record, reason);
}

std::uint64_t ImuLogReader::bytes_read() const { return csv_ ? csv_->bytes_read() : bin_->bytes_read(); }
std::uint64_t ImuLogReader::file_size() const { return csv_ ? csv_->file_size() : bin_->file_size(); }
const CsvReaderOptions& ImuLogReader::options() const { return csv_ ? csv_->options() : bin_->options(); }
std::uint32_t ImuLogReader::gap() const { return csv_ ? csv_->gap() : bin_->gap(); }

bool ImuLogReader::next(models::ImuSample& s) {
  const double* r = nullptr;
  if (bin_) {
    r = bin_->next();
    if (r == nullptr) return false;
  } else {
    if (!csv_->next(row_)) return false;
    r = row_.data();
  }
  s.t = r[time_index_] * time_scale_ + time_offset_;
  // the row's own interval: after a bridged gap of g missing samples, 1 / (g + 1) of the span
  const double dt = rows_ > 0 ? (s.t - t_prev_) / (1.0 + gap()) : 0.0;
  const double gyro = rates_ ? gyro_scale_ * dt : gyro_scale_;
  const double accel = rates_ ? accel_scale_ * dt : accel_scale_;
  for (int i = 0; i < 3; ++i) {
    s.dtheta[i] = axis_sign_[i] * (r[gyro_index_[i]] * gyro);
    s.dvel[i] = axis_sign_[i] * (r[accel_index_[i]] * accel);
  }
  s.enc_x = enc_index_[0] < 0 ? 0.0 : enc_sign_[0] * (r[enc_index_[0]] * enc_scale_);
  s.enc_z = enc_index_[1] < 0 ? 0.0 : enc_sign_[1] * (r[enc_index_[1]] * enc_scale_);
  for (std::size_t i = 0; i < extra_index_.size(); ++i) extra_values_[i] = r[extra_index_[i]];
  if (rows_++ > 0) check_plausible(s);  // the first row is t0: its increments are not used
  t_prev_ = s.t;
  enc_x_prev_ = s.enc_x;
  enc_z_prev_ = s.enc_z;
  return true;
}

void ImuLogReader::check_plausible(const models::ImuSample& s) const {
  const double span = s.t - t_prev_;  // > 0: the reader checked that time increases
  const double dt = span / (1.0 + gap());  // the increments' own interval (a bridged gap: less than the span)
  const auto fail = [&](std::size_t column, const char* what, double value, const char* unit, double limit,
                        const char* option) {
    this->fail("column '" + names_[column] + "': " + what + " " + format_double(value) + " " + unit +
               " is beyond the plausible " + format_double(limit) + " " + unit + " (" + option + ")");
  };
  const CsvReaderOptions& options = this->options();
  const double max_rate = options.max_rate_deg_s * units::kDegToRad;
  if (max_rate > 0.0) {
    for (int i = 0; i < 3; ++i)
      if (std::abs(s.dtheta[i]) > max_rate * dt)
        fail(1 + i, "mean angular rate", std::abs(s.dtheta[i]) / dt * units::kRadToDeg, "deg/s",
             options.max_rate_deg_s, "--max-rate-deg-s");
    const double steps[2] = {rotation::wrap_pi(s.enc_x - enc_x_prev_), rotation::wrap_pi(s.enc_z - enc_z_prev_)};
    for (int i = 0; i < 2; ++i)
      if (std::abs(steps[i]) > max_rate * span)
        fail(7 + i, "encoder rate", std::abs(steps[i]) / span * units::kRadToDeg, "deg/s", options.max_rate_deg_s,
             "--max-rate-deg-s");
  }
  const double max_force = options.max_specific_force_g * units::kStandardGravity;
  if (max_force > 0.0)
    for (int i = 0; i < 3; ++i)
      if (std::abs(s.dvel[i]) > max_force * dt)
        fail(4 + i, "mean specific force", std::abs(s.dvel[i]) / dt / units::kStandardGravity, "g",
             options.max_specific_force_g, "--max-specific-force-g");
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
  put_imu(row_.data(), s);
  std::copy(extra.begin(), extra.end(), row_.begin() + kImuColumns.size());
  csv_.write_row(row_);
}

AnyImuLogWriter::AnyImuLogWriter(const std::string& path, LogFormat format, double rate_hz,
                                 std::span<const std::string> extra_columns)
    : format_(format), path_(path), extras_(extra_columns.size()) {
  switch (format_) {
    case LogFormat::RinsCsv:
      csv_.emplace(path, extra_columns);
      break;
    case LogFormat::RinsBin: {
      std::vector<std::pair<std::string, std::string>> columns;
      constexpr std::array<std::string_view, 9> kUnits = {"s", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad", "rad"};
      for (std::size_t i = 0; i < kImuColumns.size(); ++i) columns.emplace_back(kImuColumns[i], kUnits[i]);
      for (const auto& c : extra_columns) columns.emplace_back(c, "");
      bin_.emplace(path, columns, rate_hz);
      row_.resize(columns.size());
      break;
    }
    case LogFormat::KfGins:
    case LogFormat::Psins:
      if (!extra_columns.empty())
        throw InputError(std::string(log_format_name(format_)) + " has no extra columns; the log has " +
                         std::to_string(extra_columns.size()) + " (convert to rins-csv or rins-bin to keep them)");
      text_ = std::fopen(path.c_str(), "wb");
      if (text_ == nullptr) throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));
      text_buffer_.resize(1 << 20);
      std::setvbuf(text_, text_buffer_.data(), _IOFBF, text_buffer_.size());
      break;
    case LogFormat::CsvMap:
      throw InputError("convert: csv-map is an input format only (write rins-csv, rins-bin, kf-gins or psins)");
  }
}

void AnyImuLogWriter::write(const models::ImuSample& s, std::span<const double> extra) {
  if (extra.size() != extras_) throw std::logic_error(path_ + ": extra values do not match the extra columns");
  ++rows_;
  if (csv_) return csv_->write(s, extra);
  if (bin_) {
    put_imu(row_.data(), s);
    std::copy(extra.begin(), extra.end(), row_.begin() + kImuColumns.size());
    return bin_->write(row_);
  }
  if (s.enc_x != 0.0 || s.enc_z != 0.0)
    throw InputError(std::string(log_format_name(format_)) + " is for a fixed IMU: row " + std::to_string(rows_) +
                     " (t = " + format_double(s.t) + " s) has encoder angles " + format_double(s.enc_x) + ", " +
                     format_double(s.enc_z) + " rad (convert a log with the gimbals locked at 0)");
  double v[7];
  if (format_ == LogFormat::KfGins) {  // s (right, forward, up) to FRD: x = s_y, y = s_x, z = -s_z
    v[0] = s.t;
    v[1] = s.dtheta.y(), v[2] = s.dtheta.x(), v[3] = -s.dtheta.z();
    v[4] = s.dvel.y(), v[5] = s.dvel.x(), v[6] = -s.dvel.z();
  } else {
    v[0] = s.dtheta.x(), v[1] = s.dtheta.y(), v[2] = s.dtheta.z();
    v[3] = s.dvel.x(), v[4] = s.dvel.y(), v[5] = s.dvel.z();
    v[6] = s.t;
  }
  char line[7 * 32];
  char* p = line;
  for (int i = 0; i < 7; ++i) {
    if (!std::isfinite(v[i])) throw NumericalError(path_ + ": a non-finite value is never written");
    if (i > 0) *p++ = ' ';
    p = std::to_chars(p, line + sizeof line, v[i]).ptr;
  }
  *p++ = '\n';
  std::fwrite(line, 1, static_cast<std::size_t>(p - line), text_);
}

void AnyImuLogWriter::close() {
  if (csv_) csv_->close();
  if (bin_) bin_->close();
  if (text_ != nullptr) {
    const bool failed = std::ferror(text_) != 0;
    const bool close_failed = std::fclose(text_) != 0;
    text_ = nullptr;
    if (failed || close_failed) throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
  }
}

void write_imu_log(const std::string& path, std::span<const models::ImuSample> samples) {
  ImuLogWriter w(path);
  for (const auto& s : samples) w.write(s);
  w.close();
}

ConvertSummary convert_log(const std::string& in, const LogFormatSpec& spec, CsvReaderOptions options,
                           const std::string& out, LogFormat out_format) {
  ImuLogReader reader(in, spec, options);
  ConvertSummary summary;
  models::ImuSample first, second;
  if (!reader.next(first)) throw LogError(shown_path(in) + ": no data rows");
  std::vector<double> first_extra(reader.extra_values().begin(), reader.extra_values().end());
  const bool two = reader.next(second);
  summary.rate_hz = two ? 1.0 / (second.t - first.t) : 0.0;
  summary.extra_columns = reader.extra_columns().size();
  const std::string temp = out + ".tmp";
  try {
    AnyImuLogWriter writer(temp, out_format, summary.rate_hz,
                           std::vector<std::string>(reader.extra_columns().begin(), reader.extra_columns().end()));
    writer.write(first, first_extra);
    summary.rows = 1;
    if (two) {
      models::ImuSample s = second;
      do {
        writer.write(s, reader.extra_values());
        ++summary.rows;
      } while (reader.next(s));
    }
    writer.close();
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(temp, ec);
    throw;
  }
  std::filesystem::rename(temp, out);
  return summary;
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
