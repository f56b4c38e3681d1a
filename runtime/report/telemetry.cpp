#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>

#include "io/write_file.h"
#include "report/report.h"

namespace fms::report {

namespace {

// The file a telemetry observer writes, opened before the observer that holds a reference to it.
struct TelemetryFileHolder {
  std::ofstream file;
};

class TelemetryFileObserver : private TelemetryFileHolder, public TelemetryObserver {
 public:
  TelemetryFileObserver(std::ofstream f, TelemetryFormat format)
      : TelemetryFileHolder{std::move(f)}, TelemetryObserver(file, format) {}
};

}  // namespace

Result<std::unique_ptr<TelemetryObserver>> open_telemetry(const std::string& path) {
  const TelemetryFormat format = telemetry_format_for(path);
  if (io::is_standard_output(path)) return std::make_unique<TelemetryObserver>(std::cout, format);
  errno = 0;
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) {
    const int err = errno;
    return fail("cannot write " + path + ": " + (err != 0 ? std::strerror(err) : "cannot open"),
                std::nullopt, ErrorKind::kIo);
  }
  return std::unique_ptr<TelemetryObserver>(
      std::make_unique<TelemetryFileObserver>(std::move(file), format));
}

TelemetryFormat telemetry_format_for(const std::string& path) {
  return path.size() > 6 && path.substr(path.size() - 6) == ".jsonl" ? TelemetryFormat::kJsonLines
                                                                     : TelemetryFormat::kCsv;
}

TelemetryWriter::TelemetryWriter(std::ostream& out, TelemetryFormat format)
    : out_(out), format_(format) {}

namespace {
constexpr const char* kStateNames[model::kNumStates] = {
    "x", "y", "z", "phi", "theta", "psi", "u", "v", "p", "q", "a1s", "b1s", "w", "r", "r_fb"};
constexpr const char* kInputNames[model::kNumInputs] = {"u_a1s", "u_b1s", "u_thetaM", "u_rref"};
constexpr const char* kRefNames[4] = {"ref_x", "ref_y", "ref_z", "ref_psi"};
}  // namespace

void TelemetryWriter::write(const TelemetryRecord& r) {
  out_ << std::setprecision(9);
  if (format_ == TelemetryFormat::kCsv) {
    if (!header_written_) {
      out_ << "t,vehicle";
      for (const char* n : kStateNames) out_ << ',' << n;
      for (const char* n : kInputNames) out_ << ',' << n;
      for (const char* n : kRefNames) out_ << ',' << n;
      out_ << ",solve_ms,iterations,status\n";
      header_written_ = true;
    }
    out_ << r.t_s << ',' << r.vehicle;
    for (int i = 0; i < model::kNumStates; ++i) out_ << ',' << r.x[i];
    for (int j = 0; j < model::kNumInputs; ++j) out_ << ',' << r.u[j];
    for (int k = 0; k < 4; ++k) out_ << ',' << r.reference[k];
    out_ << ',' << r.solve_ms << ',' << r.iterations << ',' << r.status << '\n';
    return;
  }
  // JSON has no NaN/inf literals: write null so that a reader never chokes on a bad record.
  auto num = [&](double v) {
    if (std::isfinite(v))
      out_ << v;
    else
      out_ << "null";
  };
  out_ << "{\"t\":";
  num(r.t_s);
  out_ << ",\"vehicle\":" << r.vehicle;
  for (int i = 0; i < model::kNumStates; ++i) {
    out_ << ",\"" << kStateNames[i] << "\":";
    num(r.x[i]);
  }
  for (int j = 0; j < model::kNumInputs; ++j) {
    out_ << ",\"" << kInputNames[j] << "\":";
    num(r.u[j]);
  }
  for (int k = 0; k < 4; ++k) {
    out_ << ",\"" << kRefNames[k] << "\":";
    num(r.reference[k]);
  }
  out_ << ",\"solve_ms\":";
  num(r.solve_ms);
  out_ << ",\"iterations\":" << r.iterations << ",\"status\":\"" << r.status << "\"}\n";
}

void TelemetryObserver::on_tick(const host::TickSample& s) {
  TelemetryRecord r;
  r.t_s = s.t_s;
  r.vehicle = static_cast<int>(s.vehicle);
  r.x = *s.truth;
  r.u = *s.input;
  r.reference << s.reference->x, s.reference->y, s.reference->z, s.reference->psi;
  r.solve_ms = s.output->stats.solve_ms;
  r.iterations = s.output->stats.iterations;
  r.status = tracker::to_string(s.output->stats.status);
  writer_.write(r);
}

}  // namespace fms::report
