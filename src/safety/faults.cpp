#include "safety/faults.hpp"

#include <cstdio>

namespace vgfc::safety {

const char* toString(Severity s) {
  switch (s) {
    case Severity::kWarning: return "warning";
    case Severity::kStop: return "stop";
    case Severity::kEStop: return "estop";
  }
  return "?";
}

const char* toString(FaultKind k) {
  switch (k) {
    case FaultKind::kNone: return "none";
    case FaultKind::kCommandNotFinite: return "command_not_finite";
    case FaultKind::kJointLimit: return "joint_limit";
    case FaultKind::kJointSpeed: return "joint_speed";
    case FaultKind::kWorkspace: return "workspace";
    case FaultKind::kForceLimit: return "force_limit";
    case FaultKind::kForceSaturated: return "force_saturated";
    case FaultKind::kForceSensor: return "force_sensor";
    case FaultKind::kForceWatchdog: return "force_watchdog";
    case FaultKind::kCameraWatchdog: return "camera_watchdog";
    case FaultKind::kCameraError: return "camera_error";
    case FaultKind::kHeartbeatLost: return "heartbeat_lost";
    case FaultKind::kDriveEmergency: return "drive_emergency";
    case FaultKind::kDriveFault: return "drive_fault";
    case FaultKind::kBusOff: return "bus_off";
    case FaultKind::kBusError: return "bus_error";
    case FaultKind::kDriveNotOperational: return "drive_not_operational";
    case FaultKind::kDriveFeedbackLost: return "drive_feedback_lost";
    case FaultKind::kSetpointRange: return "setpoint_range";
    case FaultKind::kDriveConfig: return "drive_config";
    case FaultKind::kDeadline: return "deadline";
    case FaultKind::kTelemetryDropped: return "telemetry_dropped";
    case FaultKind::kEStopRequest: return "estop_request";
    case FaultKind::kMissionFailed: return "mission_failed";
    case FaultKind::kCount: break;
  }
  return "?";
}

Severity severityOf(FaultKind k) {
  switch (k) {
    case FaultKind::kForceLimit:
    case FaultKind::kForceSaturated:
    case FaultKind::kEStopRequest:
      return Severity::kEStop;
    case FaultKind::kNone:
    case FaultKind::kCameraError:
    case FaultKind::kTelemetryDropped:
    case FaultKind::kCount:
      return Severity::kWarning;
    default:
      return Severity::kStop;
  }
}

void describeFaults(std::uint32_t mask, char* buf, std::size_t n) {
  if (n == 0) return;
  buf[0] = '\0';
  std::size_t used = 0;
  for (int i = 1; i < static_cast<int>(FaultKind::kCount); ++i) {
    if ((mask & (1u << i)) == 0) continue;
    const int w = std::snprintf(buf + used, n - used, "%s%s", used ? "," : "", toString(static_cast<FaultKind>(i)));
    if (w < 0 || static_cast<std::size_t>(w) >= n - used) return;
    used += static_cast<std::size_t>(w);
  }
  if (used == 0) std::snprintf(buf, n, "none");
}

}  // namespace vgfc::safety
