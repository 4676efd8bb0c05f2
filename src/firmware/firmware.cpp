// The firmware's construction and boot: its parameters, the exit code of each outcome, init()
// (may allocate: the parameter groups, the task table's rates, the telemetry file, the console).
// The loop is in loop.cpp, run control in run_control.cpp, the service thread in service.cpp,
// the summary in summary.cpp.
#include "firmware/firmware.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "base/version.hpp"
#include "firmware/exit_codes.hpp"

namespace vgfc::firmware {

const ParamDef kFirmwareParams[kFirmwareParamCount] = {
    {"LOOP_RATE_HZ", ParamType::kInt, 1, 1000, 250, "Hz", "control loop rate (the thesis ran 15 Hz)", true},
    {"TLM_DECIMATE", ParamType::kInt, 1, 1000, 1, "", "write one telemetry record every N ticks", false},
    {"FORCE_FILTER", ParamType::kInt, 0, 6, 2, "", "force sensor filter channel (JR3: 0 none, 1..6 low-pass)", false},
    {"TLM_MAX_MB", ParamType::kInt, 1, 1048576, 1024, "MiB", "telemetry.csv size limit: past half of it the rows thin out", true},
};

bool registerFirmwareParams(ParamTable* params) {
  if (params->find(kFirmwareParams[0].name) < 0 && params->add(kFirmwareParams, kFirmwareParamCount) < 0) return false;
  return safety::registerSafetyParams(params);
}

int exitCode(Outcome o) {
  switch (o) {
    case Outcome::kDone: return kExitDone;
    case Outcome::kStopped: return kExitStopped;
    case Outcome::kNone:
    case Outcome::kFailed: return kExitFailed;
    case Outcome::kDevice: return kExitDeviceMissing;
    case Outcome::kEStop: return kExitEStop;
  }
  return kExitFailed;
}

Firmware::Firmware(const hal::Hal& hal, Mission* mission, ParamTable* params, const FirmwareConfig& config)
    : hal_(hal), mission_(mission), params_(params), config_(config), robot_(config.geometry, config.limits) {
  std::snprintf(version_, sizeof version_, "vgfc %s (%s)", vgfc::version(), architecture());
}

Firmware::~Firmware() {
  service_stop_.store(true);
  if (service_.joinable()) service_.join();
}

const char* Firmware::version() const { return version_; }

int Firmware::init(std::string* error) {
  if (!hal_.complete()) {
    *error = "the board left a device of the HAL unset";
    return kExitDeviceMissing;
  }
  if (mission_ == nullptr) {
    *error = "no mission";
    return kExitBadInput;
  }
  if (!registerFirmwareParams(params_) || !supervisor_.init(params_, config_.limits, &robot_)) {
    *error = "the parameter table refused the firmware's parameters";
    return kExitBadInput;
  }
  param_base_ = params_->find(kFirmwareParams[0].name);
  stop_decel_param_ = params_->find(safety::kSafetyParams[safety::kSafeStopDecel].name);
  const int rate_hz = static_cast<int>(params_->get(param_base_ + kLoopRateHz));
  period_ns_ = hal::kNsPerS / rate_hz;
  period_s_ = static_cast<double>(period_ns_) * 1e-9;
  for (int i = 0; i < kTaskCount; ++i) {
    const TaskDef& d = kTaskDefs[i];
    const int task_rate = d.rate_hz == 0 || d.rate_hz > rate_hz ? rate_hz : d.rate_hz;
    // The table's budgets are for the 4 ms tick (they add up to 80 % of it); a shorter period
    // shrinks them in proportion, so that they add up to the same share of every period.
    const int budget_us = std::max(1, static_cast<int>(std::lround(d.budget_us * std::min(1.0, period_s_ / kBudgetPeriod_s))));
    tasks_[static_cast<std::size_t>(i)] = TaskStats{d.name, task_rate, budget_us, PerfCounter{}};
    dividers_[static_cast<std::size_t>(i)] = std::max(1, static_cast<int>(std::lround(double(rate_hz) / task_rate)));
  }
  applyParams();
  telemetry_limit_bytes_ = static_cast<std::uint64_t>(params_->get(param_base_ + kTelemetryMaxMb)) << 20;
  telemetry_next_halving_ = telemetry_limit_bytes_ / 2;
  if (!config_.out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(config_.out_dir, ec);
    if (ec) {
      *error = config_.out_dir + ": cannot create the output directory (" + ec.message() + ")";
      return kExitBadInput;
    }
    char err[256];
    const std::string path = config_.out_dir + "/telemetry.csv";
    if (!csv_.open(path.c_str(), mission_->channelNames(), err, sizeof err)) {
      *error = err;
      return kExitBadInput;
    }
  }
  if (!config_.record_dir.empty()) {
    int max_pixels = 0;
    for (int k = 0; k < hal::kCameraCount; ++k)
      max_pixels = std::max(max_pixels, hal_.cameras[k]->width() * hal_.cameras[k]->height());
    if (!recorder_.open(config_.record_dir, hal::kCameraCount, max_pixels, hal_.clock->simulated(), error))
      return kExitBadInput;
  }
  if (hal_.console != nullptr) console_ = std::make_unique<console::Console>(hal_.console, this);
  std::snprintf(snap_local_.board, sizeof snap_local_.board, "%s", config_.board_name.c_str());
  std::snprintf(snap_local_.mission, sizeof snap_local_.mission, "%s", mission_->name());
  snap_shared_ = snap_local_;
  return 0;
}

}  // namespace vgfc::firmware
