#include "daemon/cli/imu_filter_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <ostream>
#include <sstream>
#include <system_error>

#include "daemon/cli/csv_reader.hpp"
#include "fusion/orientation_filter.hpp"

namespace demtrack::daemon {

namespace {

constexpr std::array<const char*, 7> kRequired = {"t", "gx", "gy", "gz", "ax", "ay", "az"};
constexpr std::array<const char*, 3> kMag = {"mx", "my", "mz"};

bool is_empty_field(const CsvField& f) {
  return f.text.find_first_not_of(" \t") == std::string_view::npos;
}

std::string trimmed(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

void append_number(std::string& out, double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), res.ptr);
}

}  // namespace

ImuCsv read_imu_csv(std::istream& in, const std::string& name, bool read_mag) {
  CsvReader reader(in, name);
  const auto& header = reader.header();
  for (std::size_t i = 0; i < header.size(); ++i) {
    const std::string& h = header[i];
    const bool known = std::find(kRequired.begin(), kRequired.end(), h) != kRequired.end() ||
                       std::find(kMag.begin(), kMag.end(), h) != kMag.end();
    if (!known) throw reader.error_at(1, "unknown column '" + h + "' in header");
    if (std::count(header.begin(), header.end(), h) > 1) {
      throw reader.error_at(1, "duplicate column '" + h + "' in header");
    }
  }
  std::array<std::size_t, 7> req{};
  for (std::size_t i = 0; i < kRequired.size(); ++i) {
    const auto idx = reader.find(kRequired[i]);
    if (!idx)
      throw reader.error_at(1, std::string("missing column '") + kRequired[i] + "' in header");
    req[i] = *idx;
  }
  std::array<std::size_t, 3> mag{};
  std::size_t mag_found = 0;
  for (std::size_t i = 0; i < kMag.size(); ++i) {
    if (const auto idx = reader.find(kMag[i])) {
      mag[i] = *idx;
      ++mag_found;
    }
  }
  if (mag_found != 0 && mag_found != 3) {
    throw reader.error_at(1, "header has only some of mx,my,mz (need all three or none)");
  }

  ImuCsv out;
  out.has_mag_columns = mag_found == 3;
  const bool use_mag = out.has_mag_columns && read_mag;
  std::vector<CsvField> f;
  while (reader.next(f)) {
    ImuCsvRow row;
    row.t_s = reader.number(f, req[0]);
    if (!std::isfinite(row.t_s) || std::abs(row.t_s) > 9.0e9) {
      throw reader.error_at(f[req[0]].column,
                            "column 't': time must be a finite number of seconds");
    }
    row.t_text = trimmed(f[req[0]].text);
    for (int k = 0; k < 3; ++k) {
      row.gyro[k] = reader.number(f, req[1 + k]);
      row.acc[k] = reader.number(f, req[4 + k]);
    }
    if (use_mag) {
      const int empty = static_cast<int>(is_empty_field(f[mag[0]])) +
                        static_cast<int>(is_empty_field(f[mag[1]])) +
                        static_cast<int>(is_empty_field(f[mag[2]]));
      if (empty == 0) {
        Eigen::Vector3d m;
        for (int k = 0; k < 3; ++k) m[k] = reader.number(f, mag[k]);
        row.mag = m;
      } else if (empty != 3) {
        for (std::size_t k = 0; k < 3; ++k) {
          if (is_empty_field(f[mag[k]])) {
            throw reader.error_at(f[mag[k]].column,
                                  std::string("column '") + kMag[k] +
                                      "': empty field (mx,my,mz must be all set or all empty)");
          }
        }
      }
    }
    out.rows.push_back(std::move(row));
  }
  return out;
}

std::optional<double> derive_rate_hz(const std::vector<ImuCsvRow>& rows) {
  std::vector<double> steps;
  steps.reserve(rows.size());
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double d = rows[i].t_s - rows[i - 1].t_s;
    if (d > 0.0) steps.push_back(d);
  }
  if (steps.empty()) return std::nullopt;
  // The median is robust to the odd gap or duplicated timestamp.
  const auto mid = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
  std::nth_element(steps.begin(), mid, steps.end());
  return 1.0 / *mid;
}

int run_imu_filter(const ImuFilterOptions& options, std::ostream& err) {
  std::ifstream in(options.input, std::ios::binary);
  if (!in) {
    err << "imu-filter: cannot open " << options.input << ": "
        << std::generic_category().message(errno) << "\n";
    return 1;
  }
  ImuCsv csv;
  try {
    csv = read_imu_csv(in, options.input, !options.no_mag);
  } catch (const CsvError& e) {
    err << "imu-filter: " << e.what() << "\n";
    return 1;
  }

  double rate = 0.0;
  if (options.rate_hz) {
    rate = *options.rate_hz;
    if (!std::isfinite(rate) || rate <= 0.0) {
      err << "imu-filter: --rate must be a positive number of Hz\n";
      return 1;
    }
  } else {
    const auto derived = derive_rate_hz(csv.rows);
    if (!derived) {
      err << "imu-filter: " << options.input
          << ": cannot derive the sample rate from t (fewer than two increasing timestamps); "
             "pass --rate HZ\n";
      return 1;
    }
    rate = *derived;
  }

  fusion::OrientationFilter filter(1.0 / rate);
  const bool fixed_rate = options.rate_hz.has_value();
  const double t0 = csv.rows.empty() ? 0.0 : csv.rows.front().t_s;

  std::string out;
  out.reserve(csv.rows.size() * 80 + 32);
  out += "t,qw,qx,qy,qz\n";
  for (const ImuCsvRow& r : csv.rows) {
    const Eigen::Vector3d* mag = r.mag ? &*r.mag : nullptr;
    if (fixed_rate) {
      filter.update_dt(1.0 / rate, r.gyro, r.acc, mag);
    } else {
      const auto t_ns = static_cast<std::int64_t>(std::llround((r.t_s - t0) * 1e9));
      filter.update(t_ns, r.gyro, r.acc, mag);
    }
    const Eigen::Quaterniond q = filter.orientation();
    out += r.t_text;
    for (const double v : {q.w(), q.x(), q.y(), q.z()}) {
      out += ',';
      append_number(out, v);
    }
    out += '\n';
  }

  std::ofstream of(options.output, std::ios::binary | std::ios::trunc);
  if (!of) {
    err << "imu-filter: cannot write " << options.output << ": "
        << std::generic_category().message(errno) << "\n";
    return 1;
  }
  of << out;
  of.close();
  if (!of) {
    err << "imu-filter: write to " << options.output << " failed\n";
    return 1;
  }

  const auto& c = filter.counters();
  const std::uint64_t skipped = c.non_finite_gyro + c.non_monotonic_time + c.bad_dt;
  if (skipped + c.non_finite_acc + c.zero_acc + c.non_finite_mag + c.zero_mag + c.time_gaps > 0) {
    err << "imu-filter: " << csv.rows.size() << " rows; skipped " << c.non_finite_gyro
        << " non-finite gyro, " << c.non_monotonic_time << " non-increasing t; ignored "
        << c.non_finite_acc << " non-finite acc, " << c.zero_acc << " zero acc, "
        << c.non_finite_mag << " non-finite mag, " << c.zero_mag << " zero mag; " << c.time_gaps
        << " time gaps\n";
  }
  return 0;
}

void add_imu_filter_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<ImuFilterOptions>();
  auto rate = std::make_shared<double>(0.0);
  CLI::App* cmd = app.add_subcommand(
      "imu-filter", "Estimate sensor->ENU orientation from a raw IMU CSV (offline)");
  cmd->add_option("IN", opts->input,
                  "input CSV: t,gx,gy,gz,ax,ay,az[,mx,my,mz] (s, rad/s, m/s², µT)")
      ->required();
  cmd->add_option("OUT", opts->output, "output CSV: t,qw,qx,qy,qz (sensor -> ENU)")->required();
  cmd->add_flag("--no-mag", opts->no_mag, "ignore the magnetometer (6D orientation)");
  cmd->footer(
      "Exit codes: 0 written; 1 bad arguments, an unreadable or malformed input CSV, or an "
      "output that cannot be written.");
  CLI::Option* rate_opt =
      cmd->add_option("--rate", *rate, "sample rate in Hz (overrides the rate derived from t)")
          ->check(CLI::Validator(
              [](std::string& text) -> std::string {
                // strtod, not std::stod: no exceptions, and the whole text must parse.
                char* end = nullptr;
                const double v = std::strtod(text.c_str(), &end);
                if (end == text.c_str() || *end != '\0' || !std::isfinite(v) || v <= 0.0) {
                  return "--rate must be a positive number of Hz, got '" + text + "'";
                }
                return {};
              },
              "HZ>0"));
  cmd->callback([opts, rate, rate_opt, &exit_code] {
    ImuFilterOptions o = *opts;
    if (rate_opt->count() > 0) o.rate_hz = *rate;
    std::ostringstream err;
    exit_code = run_imu_filter(o, err);
    std::fputs(err.str().c_str(), stderr);
  });
}

}  // namespace demtrack::daemon
