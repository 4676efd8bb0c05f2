// The simulated cell's wiring. For now: lockstep simulated time (hal/null SteppedClock), six
// fake CiA 402 drives on the in-process CAN bus behind the real CANopen master, a fake JR3
// that serves counts (the tool's weight plus seeded noise) behind the real JR3 decoding, null
// cameras, gripper and e-stop. The simulated arm, cameras and contact replace the fakes' insides
// through the same interfaces (FakeCia402Drive::setActual, FakeJr3Device::setWrench, a Camera).
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>

#include "firmware/board_api.hpp"
#include "firmware/exit_codes.hpp"
#include "hal/jr3/fake_jr3.hpp"
#include "hal/jr3/jr3_sensor.hpp"
#include "hal/null/null_hal.hpp"
#include "hal/null/stepped_clock.hpp"
#include "hal/posix/console_ports.hpp"
#include "hal/posix/posix_clock.hpp"
#include "hal/socketcan/canopen_master.hpp"
#include "hal/socketcan/fake_drive.hpp"
#include "hal/socketcan/inproc_bus.hpp"

namespace vgfc::board {
namespace {

using firmware::BoardConfig;
using firmware::Options;

constexpr char kBoardFile[] =
#include "build/gen/board/sim/board_json.inc"
    ;

// What moves between ticks: the drives' timers and the force sensor's noise.
class SimWorld : public hal::World {
 public:
  void advanceTo(hal::TimeNs t_ns) override {
    bus->advance(t_ns);
    const Vec3 f = tool_weight_n + Vec3(noise(rng), noise(rng), noise(rng));
    jr3->setWrench(f, Vec3(noise(rng), noise(rng), noise(rng)) * 0.01);
  }
  hal::InprocBus* bus = nullptr;
  hal::FakeJr3Device* jr3 = nullptr;
  Vec3 tool_weight_n = Vec3(0, 0, -9.81 * 1.2);  // gripper and pen below the sensor, 1.2 kg
  std::mt19937_64 rng;
  std::normal_distribution<double> noise{0.0, 0.05};
};

struct Devices {
  hal::SteppedClock clock;
  hal::MonotonicClock wall;
  hal::InprocBus bus{&clock};
  std::optional<hal::FakeCia402Drive> drives[6];
  std::optional<hal::CanOpenJoints> joints;
  std::optional<hal::FakeJr3Device> jr3;
  std::optional<hal::Jr3ForceSensor> force;
  hal::NullCamera cameras[2];
  hal::NullGripper gripper;
  hal::NullEStop estop;
  hal::NullPlatform platform;
  hal::ConsolePorts console;
  SimWorld world;
};
std::optional<Devices> g_devices;

int open(const BoardConfig& config, const Options& options, hal::Hal* hal, std::string* message) {
  if (!options.scene_path.empty()) {
    *message = "--scene " + options.scene_path + ": this build of the sim board has no simulated cell to read it";
    return firmware::kExitBadInput;
  }
  g_devices.emplace();
  Devices& d = *g_devices;
  const firmware::JointBusConfig& jb = config.joints;
  hal::CanOpenConfig cc;
  for (int j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(j);
    cc.node_ids[i] = static_cast<std::uint8_t>(jb.node_ids[i]);
    cc.scales[i] = hal::CountScale{jb.counts_per_rev[i] / (2.0 * 3.14159265358979323846), jb.zero_counts[i]};
    if (!hal::validScale(cc.scales[i])) {
      *message = "board file: joints.counts_per_rev: joint " + std::to_string(j + 1) + " does not fit 32-bit counts";
      return firmware::kExitBadInput;
    }
  }
  cc.convention.coupling = jb.j23_coupling;
  cc.cycle_us = 1'000'000 / config.rate_hz;
  cc.heartbeat_producer_ms = jb.heartbeat_ms;
  cc.heartbeat_timeout_ms = jb.heartbeat_timeout_ms;
  cc.feedback_timeout_cycles = jb.feedback_timeout_cycles;
  cc.sdo_timeout_ms = jb.sdo_timeout_ms;
  // The simulated drives start where the board file puts the arm, in their own counts.
  Joints q0;
  for (int j = 0; j < 6; ++j) q0[j] = jb.initial_rad[static_cast<std::size_t>(j)];
  const Joints q0_drive = cc.convention.toDrive(q0);
  for (int j = 0; j < 6; ++j) {
    std::int32_t counts = 0;
    hal::radToCounts(q0_drive[j], cc.scales[static_cast<std::size_t>(j)], &counts);
    d.drives[j].emplace(cc.node_ids[static_cast<std::size_t>(j)], &d.clock, counts);
    d.bus.attach(&*d.drives[j]);
  }
  d.joints.emplace(&d.bus, &d.clock, cc);

  std::array<std::int32_t, 6> fs = config.force.full_scale;
  if (!config.force.full_scale_given) fs = {200, 200, 400, 100, 100, 100};
  d.jr3.emplace(fs, config.force.force_unit_n, config.force.moment_unit_nm);
  d.force.emplace(&*d.jr3, &d.clock, d.jr3->calibration(), config.force.filter);

  d.world.bus = &d.bus;
  d.world.jr3 = &*d.jr3;
  d.world.rng.seed(options.seed);
  d.world.advanceTo(0);
  d.clock.setWorld(&d.world);

  hal->clock = &d.clock;
  hal->joints = &*d.joints;
  hal->force = &*d.force;
  hal->cameras = {&d.cameras[0], &d.cameras[1]};
  hal->gripper = &d.gripper;
  hal->estop = &d.estop;
  hal->platform = &d.platform;
  if (options.console != firmware::ConsoleKind::kNone) {
    char err[256];
    const auto kind = options.console == firmware::ConsoleKind::kStdio ? hal::ConsolePortKind::kStdio
                      : options.console == firmware::ConsoleKind::kPty ? hal::ConsolePortKind::kPty
                                                                        : hal::ConsolePortKind::kSerial;
    hal->console = d.console.open(kind, config.console_serial.c_str(), config.console_baud, err, sizeof err);
    if (hal->console == nullptr) {
      *message = err;
      return firmware::kExitDeviceMissing;
    }
  }
  // A person at the console works in wall-clock time; so does --realtime.
  if (options.realtime || hal->console != nullptr) d.clock.setPacing(&d.wall);
  return firmware::kExitDone;
}

void close() { g_devices.reset(); }

}  // namespace

const firmware::BoardOps& ops() {
  static const firmware::BoardOps kOps{"sim", kBoardFile, &open, &close, nullptr};
  return kOps;
}

}  // namespace vgfc::board
