#pragma once
// The files of a run (docs/DESIGN.md §5), all CSV with one header line and SI units unless the
// column name says otherwise:
//
// IMU log   t,dtheta_x,dtheta_y,dtheta_z,dvel_x,dvel_y,dvel_z,enc_x,enc_z[,extra...]
//           s; angle (rad) and velocity (m/s) increments of the IMU in s over (t − dt, t];
//           encoder angles (rad) at t. Extra named columns (temperature, ...) may follow; they
//           are read and checked as numbers and otherwise ignored by navigation.
//           The FIRST data row is the initial epoch t0: its increments are zero (not used) and
//           its encoder angles prime the gimbal-rate differentiator. Navigation starts at t0.
// truth     t,q_w,q_x,q_y,q_z,v_e,v_n,v_u,lat_deg,lon_deg,h_m,theta_x,theta_z,
//           gyro_bias_x,gyro_bias_y,gyro_bias_z,accel_bias_x,accel_bias_y,accel_bias_z
//           q = q_s^n (Hamilton, scalar first); v of O in ENU (m/s); geodetic position of O;
//           encoder angles (rad); total gyro drift (rad/s) and accelerometer bias (m/s^2) in s.
//           First row = the initial truth at t0.
// nav       t,q_w,q_x,q_y,q_z,v_e,v_n,v_u,lat_deg,lon_deg,h_m
//           [,phi_e_arcsec,phi_n_arcsec,phi_u_arcsec,dv_e,dv_n,dv_u,dp_e,dp_n,dp_u]
//           the navigation solution; with a truth, its errors: attitude error φ (ENU, arcsec,
//           nav::attitude_error), velocity error (m/s) and position error (m, ENU), all
//           computed − true. First row = the initial state at t0.
//
// Readers stream (one row in memory, whatever the length of the log) and reject bad input
// with LogError `<file>:<line>: <reason>` (see CsvReader for the checks); they never skip a row.
// Writers print shortest round-trip decimals: what is read back is bit-identical.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "config/scenario.hpp"
#include "models/geodesy.hpp"
#include "models/simulator.hpp"
#include "nav/strapdown.hpp"
#include "tools/bin_log.hpp"
#include "tools/csv.hpp"

namespace rins::tools {

/// Column names of nav.csv, in file order.
std::span<const std::string_view> nav_columns(bool with_errors);

// ---- IMU log --------------------------------------------------------------------------------

/// The formats of an IMU log (`--log-format`; tools/README.md):
/// - RinsCsv: the CSV above;
/// - RinsBin: the binary log of tools/bin_log.hpp, the same columns;
/// - KfGins: KF-GINS IMU text, 7 fields a row (GPS seconds of week, Δθ x y z rad, Δv x y z m/s,
///   FRD axes), a fixed IMU; s = (y, x, −z) of FRD: s right-forward-up (docs/DESIGN.md §1);
/// - Psins: PSINS `[wm vm t]` text rows (wm rad, vm m/s, t s; right-forward-up axes = s), a fixed IMU;
/// - CsvMap: a CSV with a header, read as the scenario's `log:` section says (config::LogMapping).
/// Text formats other than rins-csv separate fields by runs of spaces, tabs or commas.
enum class LogFormat { RinsCsv, RinsBin, KfGins, Psins, CsvMap };

/// "rins-csv", "rins-bin", "kf-gins", "psins", "csv-map".
std::string_view log_format_name(LogFormat f);
std::span<const std::string_view> log_format_names();
/// Throws InputError naming the allowed names.
LogFormat parse_log_format(std::string_view name);

struct LogFormatSpec {
  LogFormat format = LogFormat::RinsCsv;
  config::LogMapping map;  ///< CsvMap: the columns and units (the scenario's `log:` section)
};

/// Where a row of a log is, kept to name it after the reader has moved on (calibrate's passes on
/// another thread): text, its line (`at`); rins-bin, its byte offset (`at`) and record number.
struct LogPlace {
  std::uint64_t at = 0;
  std::uint64_t record = 0;
};

class ImuLogReader {
 public:
  explicit ImuLogReader(const std::string& path, CsvReaderOptions options = {});
  ImuLogReader(const std::string& path, const LogFormatSpec& format, CsvReaderOptions options = {});
  /// Next sample, in SI units and the s frame; false at the end of the file. Throws LogError,
  /// also for a physically implausible sample (CsvReaderOptions::max_rate_deg_s,
  /// max_specific_force_g), naming the file, the line (or byte offset), the column and the value.
  /// Rates (csv-map `kind: rates`) become increments over (t_prev, t]; the first row's are 0.
  /// After a bridged gap (gap() > 0) the row's increments are those of its own interval
  /// ((t_prev − t) / (gap() + 1) long: rates are scaled by it), not of the whole gap.
  bool next(models::ImuSample& sample);
  /// Missing samples between the row last read and the one before it (GapPolicy::Bridge; 0: none).
  std::uint32_t gap() const;

  /// Names of the extra columns (rins-csv, rins-bin: those after the nine; csv-map: those the
  /// mapping does not use) and their values in the row last read.
  std::span<const std::string> extra_columns() const { return extra_names_; }
  std::span<const double> extra_values() const { return extra_values_; }
  /// The text reader (every format but rins-bin; std::logic_error for rins-bin).
  const CsvReader& csv() const;
  LogFormat format() const { return format_; }
  const std::string& path() const;
  /// "<file>:<line>" of the row last read (text), "<file>:offset <byte>" (rins-bin).
  std::string location() const;
  /// Throws LogError for the row last read (its line or offset).
  [[noreturn]] void fail(const std::string& reason) const;
  /// The place of the row last read; location() and fail() for a place taken earlier (the same
  /// text as when that row was the last read). These read only the reader's path: they may be
  /// called from another thread while this one reads on.
  LogPlace place() const;
  std::string location(const LogPlace& place) const;
  [[noreturn]] void fail(const LogPlace& place, const std::string& reason) const;
  std::uint64_t bytes_read() const;
  std::uint64_t file_size() const;

 private:
  void open_text(const std::string& path, const LogFormatSpec& spec, CsvReaderOptions options);
  void check_plausible(const models::ImuSample& sample) const;
  const CsvReaderOptions& options() const;

  LogFormat format_ = LogFormat::RinsCsv;
  std::unique_ptr<CsvReader> csv_;
  std::unique_ptr<BinLogReader> bin_;
  std::vector<double> row_;
  // the mapping of a row to a sample: s_i = sign_i · scale · row[index_i] (· dt for rates)
  std::size_t time_index_ = 0;
  double time_scale_ = 1.0, time_offset_ = 0.0;
  std::size_t gyro_index_[3] = {1, 2, 3}, accel_index_[3] = {4, 5, 6};
  double axis_sign_[3] = {1.0, 1.0, 1.0};
  double gyro_scale_ = 1.0, accel_scale_ = 1.0;
  bool rates_ = false;
  int enc_index_[2] = {7, 8};  // -1: none (0 rad)
  double enc_sign_[2] = {1.0, 1.0};
  double enc_scale_ = 1.0;
  std::string names_[9];  // the source column behind t, dtheta_x..z, dvel_x..z, enc_x, enc_z
  std::vector<std::size_t> extra_index_;
  std::vector<std::string> extra_names_;
  std::vector<double> extra_values_;
  std::size_t rows_ = 0;
  double t_prev_ = 0.0, enc_x_prev_ = 0.0, enc_z_prev_ = 0.0;
};

/// The whole log in memory (for tests and short logs). Throws LogError.
std::vector<models::ImuSample> read_imu_log(const std::string& path, CsvReaderOptions options = {});

class ImuLogWriter {
 public:
  /// Throws std::runtime_error if the file cannot be created.
  explicit ImuLogWriter(const std::string& path, std::span<const std::string> extra_columns = {});
  /// `extra` must have one value per extra column.
  void write(const models::ImuSample& sample, std::span<const double> extra = {});
  void close() { csv_.close(); }

 private:
  CsvWriter csv_;
  std::vector<double> row_;
};

/// Writes an IMU log in any format but csv-map (`rins convert`): rins-csv and rins-bin with the
/// extra columns; kf-gins and psins (text, shortest round-trip decimals, space-separated) only
/// for a fixed IMU: a sample with an encoder angle other than 0 is refused (InputError).
class AnyImuLogWriter {
 public:
  AnyImuLogWriter(const std::string& path, LogFormat format, double rate_hz,
                  std::span<const std::string> extra_columns = {});
  void write(const models::ImuSample& sample, std::span<const double> extra = {});
  void close();

 private:
  LogFormat format_;
  std::string path_;
  std::optional<ImuLogWriter> csv_;
  std::optional<BinLogWriter> bin_;
  std::FILE* text_ = nullptr;
  std::vector<char> text_buffer_;
  std::vector<double> row_;
  std::size_t extras_ = 0;
  std::uint64_t rows_ = 0;
};

void write_imu_log(const std::string& path, std::span<const models::ImuSample> samples);

struct ConvertSummary {
  std::uint64_t rows = 0;   ///< t0 included
  double rate_hz = 0.0;     ///< 1 / the first interval (written into a rins-bin header)
  std::size_t extra_columns = 0;
};
/// Reads the log `in` (its format `spec`, checks `options`) and writes it to `out` in `out_format`
/// (through `out`.tmp, renamed when complete: a failed conversion leaves no `out`). Values are
/// carried bit for bit (text: shortest round-trip decimals). Throws LogError for bad input,
/// InputError for a log the output format cannot hold.
ConvertSummary convert_log(const std::string& in, const LogFormatSpec& spec, CsvReaderOptions options,
                           const std::string& out, LogFormat out_format);

// ---- truth ----------------------------------------------------------------------------------

/// |q| of a truth row may differ from 1 by this much (the rows of another program, rounded).
inline constexpr double kTruthQuaternionTolerance = 1e-3;
/// The height of a truth row within ± this, m: a base on or near the Earth's surface.
inline constexpr double kTruthMaxHeightM = 1e6;

class TruthReader {
 public:
  explicit TruthReader(const std::string& path, CsvReaderOptions options = {});
  /// Next truth state (gimbal rates and accelerations are not stored: zero). Throws LogError,
  /// also for a physically implausible row, naming the column: q not a unit quaternion (within
  /// kTruthQuaternionTolerance), |latitude| > 90°, |height| > kTruthMaxHeightM, a speed beyond
  /// kMaxSpeedAtRestMs (tools/finite.hpp), a gyro drift or accelerometer bias beyond the IMU log's
  /// plausibility limits (CsvReaderOptions::max_rate_deg_s, max_specific_force_g; 0 = off).
  bool next(models::TruthState& truth);
  const CsvReader& csv() const { return csv_; }

 private:
  void check_plausible(const models::TruthState& truth) const;
  CsvReader csv_;
  std::vector<double> row_;
};

std::vector<models::TruthState> read_truth(const std::string& path, CsvReaderOptions options = {});

class TruthWriter {
 public:
  explicit TruthWriter(const std::string& path);
  void write(const models::TruthState& truth);
  void close() { csv_.close(); }

 private:
  CsvWriter csv_;
};

// ---- navigation solution --------------------------------------------------------------------

/// Errors of a navigation state against the truth at the same time, computed − true.
struct NavErrors {
  Eigen::Vector3d phi_n = Eigen::Vector3d::Zero();  ///< attitude error φ, ENU, rad
  Eigen::Vector3d dv_n = Eigen::Vector3d::Zero();   ///< velocity error, ENU, m/s
  Eigen::Vector3d dp_n = Eigen::Vector3d::Zero();   ///< position error, ENU, m
};

NavErrors nav_errors(const nav::NavState& nav, const models::TruthState& truth);

class NavWriter {
 public:
  /// `with_errors`: add the error columns; write() must then be given the truth.
  NavWriter(const std::string& path, bool with_errors);
  void write(const nav::NavState& state, const models::TruthState* truth = nullptr);
  /// The errors of the row last written (with a truth).
  const NavErrors& last_errors() const { return errors_; }
  void close() { csv_.close(); }

 private:
  CsvWriter csv_;
  bool with_errors_;
  NavErrors errors_;
};

}  // namespace rins::tools
