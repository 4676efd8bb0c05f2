// The simulated cell's wiring (hal/sim/cell.hpp): lockstep simulated time, six fake CiA 402
// drives on the in-process CAN bus behind the real CANopen master with the simulated arm
// behind them, the fake JR3 serving the simulated sensor's counts behind the real JR3 decoding,
// two rendered cameras, the gripper's valve, a null e-stop. The scene file (docs/simulator.md,
// hal/sim/scene.hpp) says what the cell is; its controller section sets the loop rate and the
// mission's force reference (BoardOps::prepare); after the run the truth-based measures go
// into summary.json and the ink into board.pgm (BoardOps::summarize).
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>

#include "firmware/board_api.hpp"
#include "firmware/exit_codes.hpp"
#include "hal/posix/console_ports.hpp"
#include "hal/posix/posix_clock.hpp"
#include "hal/sim/assembly.hpp"
#include "hal/sim/scene.hpp"
#include "hal/sim/scripted_console.hpp"
#include "hal/sim/truth.hpp"

namespace vgfc::board {
namespace {

using hal::BoardConfig;
using firmware::Options;

constexpr char kBoardFile[] =
#include "build/gen/board/sim/board_json.inc"
    ;

struct Devices {
  hal::MonotonicClock wall;
  hal::ConsolePorts console;
  sim::CellAssembly cell;
  std::optional<sim::ScriptedConsole> script;
};
std::optional<Devices> g_devices;

struct Prepared {
  bool done = false;
  sim::CellScene scene;
  std::string out_dir;
};
Prepared g_prepared;

// The effective scene: the defaults, the --scene file, --seed, and the target mounted for the
// calibrate mission.
int effectiveScene(const Options& options, sim::CellScene* scene, std::string* message) {
  *scene = sim::defaultScene();
  if (!options.scene_path.empty() && !sim::loadScene(options.scene_path, scene, message))
    return firmware::kExitBadInput;
  if (options.seed_given) scene->seed = options.seed;
  if (options.mission == "calibrate") scene->target_mounted = true;
  return firmware::kExitDone;
}

int dumpScene(const Options& options, std::string* message) {
  sim::CellScene scene;
  const int code = effectiveScene(options, &scene, message);
  if (code != firmware::kExitDone) return code;
  std::fputs(sim::sceneToJson(scene).c_str(), stdout);
  return firmware::kExitDone;
}

int prepare(const Options& options, BoardConfig* config, mission::MissionContext* context, std::string* message) {
  const int code = effectiveScene(options, &g_prepared.scene, message);
  if (code != firmware::kExitDone) return code;
  g_prepared.done = true;
  g_prepared.out_dir = options.out_dir;
  const sim::CellScene& s = g_prepared.scene;
  config->rate_hz = s.rate_hz;
  for (hal::CameraConfig& camera : config->cameras) {  // the scene's rig renders them
    camera.width = s.rig.width;
    camera.height = s.rig.height;
    camera.fps = s.fps;
  }
  context->rate_hz = s.rate_hz;
  context->force_ref_n = s.force_ref_n;
  context->draw_dof = s.draw_dof;
  context->force_mode = s.force_mode;
  context->seed = s.seed;
  context->scene_name = s.name;
  return firmware::kExitDone;
}

int open(const BoardConfig& config, const Options& options, hal::Hal* hal, std::string* message) {
  if (!g_prepared.done) {
    const int code = effectiveScene(options, &g_prepared.scene, message);
    if (code != firmware::kExitDone) return code;
    g_prepared.out_dir = options.out_dir;
  }
  g_devices.emplace();
  Devices& d = *g_devices;
  if (!d.cell.init(g_prepared.scene, config, message)) return firmware::kExitBadInput;
  *hal = d.cell.hal();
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
  // The scene's operator types in simulated time: no pacing.
  if (!g_prepared.scene.console_script.empty()) {
    if (hal->console != nullptr) {
      *message = "--console and the scene's console_script: the cell has one console";
      return firmware::kExitBadInput;
    }
    d.script.emplace(&d.cell.clock(), g_prepared.scene.console_script);
    hal->console = &*d.script;
    if (options.realtime) d.cell.clock().setPacing(&d.wall);
    return firmware::kExitDone;
  }
  // A person at the console works in wall-clock time; so does --realtime.
  if (options.realtime || hal->console != nullptr) d.cell.clock().setPacing(&d.wall);
  return firmware::kExitDone;
}

void close() { g_devices.reset(); }

void onPhase(const char* phase) {
  if (g_devices) g_devices->cell.cell().setPhase(phase);
}

void summarize(nlohmann::json* summary) {
  if (!g_devices) return;
  const sim::SimCell& cell = g_devices->cell.cell();
  sim::summarizeTruth(cell, summary);
  if (g_prepared.out_dir.empty()) return;
  std::string error;
  const std::string path = g_prepared.out_dir + "/board.pgm";
  if (sim::writeBoardImage(cell, path, &error)) {
    (*summary)["board_image"] = "board.pgm";
  } else {
    std::fprintf(stderr, "vgfc: warning: %s\n", error.c_str());
  }
  if (sim::writeTrueForce(cell, g_prepared.out_dir + "/true_force.csv", &error)) {
    (*summary)["true_force"] = "true_force.csv";
    const sim::TruthLog& log = cell.truth();
    if (log.force_full)
      std::fprintf(stderr, "vgfc: warning: true_force.csv holds the run's first %.0f s only\n",
                   static_cast<double>(log.force_trace.size()) * sim::TruthLog::kForceTraceStep * sim::SimCell::kSubstep_s);
  } else {
    std::fprintf(stderr, "vgfc: warning: %s\n", error.c_str());
  }
}

}  // namespace

const firmware::BoardOps& ops() {
  static const firmware::SimulationOps kSimulation{&dumpScene, &prepare, &onPhase, &summarize};
  static const firmware::BoardOps kOps{"sim", kBoardFile, &open, &close, &kSimulation};
  return kOps;
}

}  // namespace vgfc::board
