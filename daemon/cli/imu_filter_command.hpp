// `demtrack imu-filter IN.csv OUT.csv [--no-mag] [--rate HZ]`: runs the
// per-IMU orientation filter (fusion/orientation_filter.hpp) over a recorded
// CSV, offline, for inspection and benchmarking.
//
// IN:  header t,gx,gy,gz,ax,ay,az[,mx,my,mz] — s, rad/s, m/s², µT, sensor
//      frame; the magnetometer columns may be absent, or empty in a row.
// OUT: t,qw,qx,qy,qz — the sensor's orientation relative to ENU (9D when a
//      magnetometer is used, 6D otherwise), one row per input row; t is
//      copied from the input.
#pragma once

#include <Eigen/Core>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace demtrack::daemon {

/// One parsed input row.
struct ImuCsvRow {
  std::string t_text;  ///< t as written (copied to the output unchanged)
  double t_s = 0.0;    ///< s
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();  ///< rad/s
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();   ///< m/s²
  std::optional<Eigen::Vector3d> mag;  ///< µT; absent when the row's mag fields are empty
};

struct ImuCsv {
  std::vector<ImuCsvRow> rows;
  bool has_mag_columns = false;
};

/// Reads an IMU CSV. Throws CsvError ("name:line:col: ...") on a missing or
/// unknown column, a wrong field count, a non-numeric or non-finite t, a
/// non-numeric value, or a partly empty magnetometer triple. NaN/inf sensor
/// values are kept: the filter skips and counts them.
ImuCsv read_imu_csv(std::istream& in, const std::string& name, bool read_mag = true);

/// Sample rate from the median positive step of t, Hz; nullopt when fewer
/// than two increasing timestamps exist.
std::optional<double> derive_rate_hz(const std::vector<ImuCsvRow>& rows);

struct ImuFilterOptions {
  std::string input;
  std::string output;
  bool no_mag = false;            ///< ignore magnetometer columns (6D)
  std::optional<double> rate_hz;  ///< overrides the rate from t; steps are then 1/rate
};

/// Runs the command; diagnostics go to `err`. Returns the exit code
/// (0 ok, 1 bad input or I/O failure).
int run_imu_filter(const ImuFilterOptions& options, std::ostream& err);

/// Registers the `imu-filter` subcommand on the `demtrack` app; its exit
/// code is stored in `exit_code` when it runs.
void add_imu_filter_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
