// Faults: what can go wrong, how bad it is, and how it is reported. A fault is a kind (one of
// a fixed list, with a stable name used in summary.json and the console), a severity, and a
// record of when, where and by how much. Severities: a warning is counted and reported; a stop
// fault stops the robot smoothly (or lets the drives quick-stop when the bus or a drive is the
// problem) and ends the mission with exit code 1; an e-stop fault trips the emergency-stop line
// at once (exit code 4).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/clock.hpp"

namespace vgfc::safety {

enum class Severity : std::uint8_t { kWarning, kStop, kEStop };
const char* toString(Severity s);

enum class FaultKind : std::uint8_t {
  kNone,
  kCommandNotFinite,  // a NaN or Inf in the joint command
  kJointLimit,        // the command leaves the joint range (minus the margin)
  kJointSpeed,        // the command moves a joint faster than allowed
  kWorkspace,         // the commanded tool point leaves the workspace box
  kForceLimit,        // |F| or |M| beyond its limit (e-stop)
  kForceSaturated,    // the force sensor saturated: the real load is unknown (e-stop)
  kForceSensor,       // the sensor flags an error
  kForceWatchdog,     // no new wrench for too long
  kCameraWatchdog,    // no new frame for too long (when the mission needs the cameras)
  kCameraError,       // a camera read failed (warning; the watchdog stops)
  kHeartbeatLost,     // a drive's heartbeat stopped
  kDriveEmergency,    // a drive sent an EMCY
  kDriveFault,        // a drive is in its fault state
  kBusOff,            // the CAN controller went bus-off
  kBusError,          // error passive, lost frames, transmit failure
  kDriveNotOperational,
  kDriveFeedbackLost,
  kSetpointRange,     // a set-point does not fit the drive's counts
  kDriveConfig,       // a drive refused its configuration
  kDeadline,          // too many deadline misses in a row
  kTelemetryDropped,  // the telemetry ring was full (warning)
  kEStopRequest,      // e-stop from the console (e-stop)
  kMissionFailed,     // the mission gave up
  kCount,
};
static_assert(static_cast<int>(FaultKind::kCount) <= 32, "fault kinds are a 32-bit mask");

const char* toString(FaultKind k);  // "force_limit", ...
Severity severityOf(FaultKind k);
constexpr std::uint32_t bit(FaultKind k) { return 1u << static_cast<unsigned>(k); }
// Names of the kinds in a mask, comma separated, into buf.
void describeFaults(std::uint32_t mask, char* buf, std::size_t n);

struct Fault {
  FaultKind kind = FaultKind::kNone;
  Severity severity = Severity::kWarning;
  hal::TimeNs t_ns = 0;
  std::uint64_t tick = 0;
  int joint = -1;       // 0-based joint concerned, -1 if none
  double value = 0.0;   // the offending value (N, rad, rad/s, m, ms ...)
  double limit = 0.0;   // the limit it broke
  char detail[128] = {};
};

}  // namespace vgfc::safety
