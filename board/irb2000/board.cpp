// The real cell's wiring: SocketCAN + the CANopen master for the six drives, the JR3 PCI
// receiver, two cameras (each through the backend its board-file entry names: IIDC or
// GenICam), the e-stop line and the gripper valve on GPIO, the console. Every
// device is opened even when an earlier one failed, so the message names all that is missing
// (exit code 3); nothing half-opened survives close().
#include <algorithm>
#include <array>
#include <cstdio>
#include <optional>
#include <vector>

#include "firmware/board_api.hpp"
#include "firmware/exit_codes.hpp"
#include "hal/cameras/camera_set.hpp"
#include "hal/socketcan/board_joints.hpp"
#include "hal/jr3/jr3_pci.hpp"
#include "hal/jr3/jr3_sensor.hpp"
#include "hal/posix/console_ports.hpp"
#include "hal/posix/gpio_line.hpp"
#include "hal/posix/posix_clock.hpp"
#include "hal/posix/posix_platform.hpp"
#include "hal/socketcan/canopen_master.hpp"
#include "hal/socketcan/socketcan_bus.hpp"

namespace vgfc::board {
namespace {

using hal::BoardConfig;
using firmware::Options;

constexpr char kBoardFile[] =
#include "build/gen/board/irb2000/board_json.inc"
    ;

struct Devices {
  hal::MonotonicClock clock;
  hal::SocketCanBus can;
  std::optional<hal::CanOpenJoints> joints;
  hal::Jr3PciDevice jr3;
  std::optional<hal::Jr3ForceSensor> force;
  hal::CameraSet cameras;
  std::array<hal::Camera*, hal::kCameraCount> camera{};
  hal::GpioLine gripper_line, estop_line;
  std::optional<hal::GpioGripper> gripper;
  std::optional<hal::GpioEStop> estop;
  hal::ConsolePorts console;
};
std::optional<Devices> g_devices;
// The process's real-time set-up: no device to open, so --check-realtime can use it alone.
hal::PosixPlatform g_platform;
hal::Platform* platform() { return &g_platform; }

int open(const BoardConfig& config, const Options& options, hal::Hal* hal, std::string* message) {
  g_devices.emplace();
  Devices& d = *g_devices;
  std::vector<std::string> missing;
  char err[256];

  // Joints.
  const hal::JointBusConfig& jb = config.joints;
  if (jb.interface.empty()) {
    *message = "board file: joints.interface: expected the SocketCAN interface name";
    return firmware::kExitBadInput;
  }
  hal::CanOpenConfig cc;
  if (!hal::canOpenConfigFromBoard(config, &cc, message) || !hal::canCycleFits(config, message))
    return firmware::kExitBadInput;
  if (!d.can.open(jb.interface.c_str(), err, sizeof err)) {
    missing.emplace_back(err);
  } else if (d.can.txQueueLen() >= 0 && d.can.txQueueLen() < 2 * hal::CanOpenJoints::kMaxTxFramesPerCycle) {
    // The kernel's default for CAN interfaces is 10: two of the master's busiest cycles must fit.
    std::snprintf(err, sizeof err,
                  "CAN interface %s: txqueuelen %d holds fewer than %d frames (two cycles of the master): "
                  "vgfc-can-up sets the board file's joints.txqueuelen, or ip link set %s txqueuelen %d",
                  jb.interface.c_str(), d.can.txQueueLen(), 2 * hal::CanOpenJoints::kMaxTxFramesPerCycle,
                  jb.interface.c_str(), std::max(jb.txqueuelen, 2 * hal::CanOpenJoints::kMaxTxFramesPerCycle));
    missing.emplace_back(err);
  }
  d.joints.emplace(&d.can, &d.clock, cc);

  // Force sensor.
  hal::Jr3Calibration cal;
  cal.force_unit_n = config.force.force_unit_n;
  cal.moment_unit_nm = config.force.moment_unit_nm;
  const std::string jr3_path = config.force.device.empty() ? "/dev/jr3" : config.force.device;
  if (!d.jr3.open(jr3_path.c_str(), config.force.dsp_memory.c_str(), err, sizeof err)) {
    missing.emplace_back(err);
  } else if (config.force.full_scale_given) {
    cal.full_scale = config.force.full_scale;
  } else if (!d.jr3.readFullScales(&cal.full_scale) || !cal.valid()) {
    missing.emplace_back("JR3 force sensor " + jr3_path + ": the card reports no valid full scales");
  }
  d.force.emplace(&d.jr3, &d.clock, cal, config.force.filter);

  // Cameras.
  if (!config.cameras_given) {
    missing.emplace_back("cameras: the board file gives none (cameras: [{\"backend\": ..., \"id\": ...}, ...])");
  } else {
    for (int k = 0; k < hal::kCameraCount; ++k) {
      std::string why;
      d.camera[static_cast<std::size_t>(k)] = d.cameras.open(k, config.cameras[static_cast<std::size_t>(k)], &why);
      if (d.camera[static_cast<std::size_t>(k)] == nullptr) missing.push_back(why);
    }
  }

  // E-stop line (a pulse train from the control tick, "run permitted") and gripper valve (open).
  if (config.estop.chip.empty()) missing.emplace_back("e-stop line: the board file gives none (estop.chip, estop.line)");
  else if (!d.estop_line.open(config.estop.chip.c_str(), static_cast<unsigned>(config.estop.line), config.estop.active_low,
                              true, "estop", err, sizeof err))
    missing.emplace_back(err);
  if (config.gripper.chip.empty()) missing.emplace_back("gripper valve: the board file gives none (gripper.chip, gripper.line)");
  else if (!d.gripper_line.open(config.gripper.chip.c_str(), static_cast<unsigned>(config.gripper.line),
                                config.gripper.active_low, false, "gripper", err, sizeof err))
    missing.emplace_back(err);
  d.estop.emplace(&d.estop_line, hal::estopTicksPerToggle(config.rate_hz, config.estop.pulse_hz));
  d.gripper.emplace(&d.gripper_line);

  // The relay must hold between two edges of the pulse train.
  {
    const int k = hal::estopTicksPerToggle(config.rate_hz, config.estop.pulse_hz);
    const double edge_ms = 1000.0 * k / config.rate_hz;
    if (config.estop.dropout_ms < 1.5 * edge_ms) {
      *message = "board file: estop.dropout_ms: " + std::to_string(config.estop.dropout_ms) +
                 " ms, expected at least 1.5 edge intervals of the pulse train (" + std::to_string(1.5 * edge_ms) +
                 " ms at rate_hz " + std::to_string(config.rate_hz) + ")";
      return firmware::kExitBadInput;
    }
  }

  // Console.
  if (options.console != firmware::ConsoleKind::kNone) {
    const auto kind = options.console == firmware::ConsoleKind::kStdio ? hal::ConsolePortKind::kStdio
                      : options.console == firmware::ConsoleKind::kPty ? hal::ConsolePortKind::kPty
                                                                        : hal::ConsolePortKind::kSerial;
    hal->console = d.console.open(kind, config.console_serial.c_str(), config.console_baud, err, sizeof err);
    if (hal->console == nullptr) missing.emplace_back(err);
  }

  if (!missing.empty()) {
    *message = "device missing or refused: ";
    for (std::size_t i = 0; i < missing.size(); ++i) *message += (i ? "; " : "") + missing[i];
    hal->console = nullptr;
    return firmware::kExitDeviceMissing;
  }
  hal->clock = &d.clock;
  hal->joints = &*d.joints;
  hal->force = &*d.force;
  hal->cameras = d.camera;
  hal->gripper = &*d.gripper;
  hal->estop = &*d.estop;
  hal->platform = &g_platform;
  return firmware::kExitDone;
}

void close() { g_devices.reset(); }

}  // namespace

const firmware::BoardOps& ops() {
  static const firmware::BoardOps kOps{"irb2000", kBoardFile, &open, &close, nullptr, &platform};  // a real cell: no simulation
  return kOps;
}

}  // namespace vgfc::board
