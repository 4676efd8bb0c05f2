#include "firmware/run.hpp"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>

#include "base/version.hpp"
#include "firmware/exit_codes.hpp"
#include "firmware/firmware.hpp"
#include "firmware/missions.hpp"
#include "firmware/run_directory.hpp"
#include "firmware/signals.hpp"
#include "io/board_file.hpp"

namespace vgfc::firmware {
namespace {

// "SAFE_WS_XMIN 2.5, SAFE_WS_XMAX 2" for the relation "SAFE_WS_XMIN < SAFE_WS_XMAX".
std::string relationValues(const ParamTable& params, const char* relation) {
  std::string text(relation), out;
  const std::size_t lt = text.find(" < ");
  for (const std::string& name : {text.substr(0, lt), text.substr(lt + 3)}) {
    char value[32];
    params.format(params.find(name.c_str()), value, sizeof value);
    out += (out.empty() ? "" : ", ") + name + " " + value;
  }
  return out;
}

}  // namespace

int runFirmware(int argc, const char* const* argv, const BoardOps& board) {
  // Every refusal is said on stderr; once the run directory is claimed, also in its summary.json.
  RunDirectory run_dir;
  const auto fail = [&](int code, const std::string& message) {
    std::fprintf(stderr, "vgfc: %s\n", message.c_str());
    run_dir.writeRefusal(board.name, code, message);
    return code;
  };
  Options options;
  std::string error;
  if (!parseOptions(argc, argv, &options, &error)) {
    std::fprintf(stderr, "vgfc: %s\n%s", error.c_str(), usage());
    return kExitBadInput;
  }
  if (options.help) {
    std::fputs(help(), stdout);
    return kExitDone;
  }
  if (options.version) {
    std::printf("vgfc %s (board %s, %s)\n", version(), board.name, architecture());
    return kExitDone;
  }
  if (options.dump_scene) {
    if (board.simulation == nullptr)
      return fail(kExitBadInput, std::string("--dump-scene: board ") + board.name + " has no scene");
    const int code = board.simulation->dump_scene(options, &error);
    if (code != kExitDone) return fail(code, error);
    return code;
  }

  // From here on a signal asks for a stop (before the loop: at its first tick), and the run
  // directory is this run's alone.
  installSignalHandlers();
  if (!options.out_dir.empty() && !run_dir.claim(options.out_dir, options.force, &error))
    return fail(kExitBadInput, error);

  // The board file.
  const std::string origin =
      options.board_path.empty() ? std::string("board/") + board.name + "/board.json (built in)" : options.board_path;
  hal::BoardConfig config;
  if (options.board_path.empty() ? !io::parseBoardConfig(board.board_file, origin, irb2000Limits(), &config, &error)
                                 : !io::readBoardConfig(options.board_path, irb2000Limits(), &config, &error))
    return fail(kExitBadInput, error);
  if (options.check_realtime) {
    // The set-up the loop would get, on this thread, without opening a device.
    RealtimeStatus status;
    startRealtime(board.platform != nullptr ? board.platform() : nullptr, realtimeRequest(config), &status);
    std::printf("vgfc %s, board %s, board file %s\n%s", version(), board.name, origin.c_str(), status.text);
    return status.refused ? kExitDeviceMissing : kExitDone;
  }

  // Parameters: defaults, then the board file, then --param.
  ParamTable params;
  if (!registerFirmwareParams(&params)) return fail(kExitBadInput, "the parameter table refused the firmware's parameters");
  const std::string mission_name = options.mission.empty() ? defaultMissionName() : options.mission;
  mission::Mission* mission = findMission(mission_name.c_str());
  if (mission == nullptr)
    return fail(kExitBadInput, "--mission: unknown mission '" + mission_name + "' (built in: " + missionNames() + ")");
  Irb2000 robot(Irb2000Geometry{}, config.limits);
  mission::MissionContext context;
  context.params = &params;
  context.robot = &robot;
  context.limits = &config.limits;
  context.seed = options.seed;
  context.calib_path = options.calib_path;
  context.scene_path = options.scene_path;
  context.out_dir = options.out_dir;
  if (board.simulation != nullptr) {
    const int code = board.simulation->prepare(options, &config, &context, &error);
    if (code != kExitDone) return fail(code, error);
  }
  context.rate_hz = config.rate_hz;
  context.image_width = config.cameras[0].width;  // both cameras' (the board file checks)
  context.image_height = config.cameras[0].height;
  context.camera_fps = config.cameras[0].fps;
  if (!mission->init(context, &error)) return fail(kExitBadInput, error);
  if (params.find("FORCE_REF_N") >= 0 &&
      params.setByName("FORCE_REF_N", context.force_ref_n, true) != ParamStatus::kOk)
    return fail(kExitBadInput, "controller.force_ref_n: out of the range of the parameter FORCE_REF_N");
  if (context.draw_dof != 0 && params.find("DRAW_6DOF") >= 0 &&
      params.setByName("DRAW_6DOF", context.draw_dof == 6 ? 1.0 : 0.0, true) != ParamStatus::kOk)
    return fail(kExitBadInput, "controller.draw_dof: the parameter DRAW_6DOF refused it");
  if (context.force_mode >= 0 && params.find("FORCE_MODE") >= 0 && params.setByName("FORCE_MODE", context.force_mode, true) != ParamStatus::kOk)
    return fail(kExitBadInput, "controller.force_mode: out of the range of the parameter FORCE_MODE");
  if (params.setByName("LOOP_RATE_HZ", config.rate_hz, true) != ParamStatus::kOk ||
      params.setByName("FORCE_FILTER", config.force.filter, true) != ParamStatus::kOk)
    return fail(kExitBadInput, origin + ": rate_hz or force_sensor.filter out of range");
  for (const auto& [name, value] : config.params) {
    const ParamStatus s = params.setByName(name.c_str(), value, true);
    if (s != ParamStatus::kOk) {
      const int i = params.find(name.c_str());
      char range[64] = "";
      if (i >= 0) std::snprintf(range, sizeof range, " [%g, %g]", params.def(i).min, params.def(i).max);
      return fail(kExitBadInput, origin + ": params." + name + ": " + toString(s) + range);
    }
  }
  for (const auto& [name, value] : options.params) {
    const ParamStatus s = params.setFromText(name.c_str(), value.c_str(), true);
    if (s != ParamStatus::kOk) {
      const int i = params.find(name.c_str());
      char range[64] = "";
      if (i >= 0) std::snprintf(range, sizeof range, " [%g, %g]", params.def(i).min, params.def(i).max);
      return fail(kExitBadInput, "--param " + name + "=" + value + ": " + toString(s) + range);
    }
  }
  if (const char* relation = params.brokenRelation())
    return fail(kExitBadInput, origin + " and --param: the parameters break " + relation + " (" +
                                   relationValues(params, relation) + ")");
  config.rate_hz = static_cast<int>(params.get(params.find("LOOP_RATE_HZ")));

  // Devices, closed on every way out from here (an exception included: the board releases the
  // bus and the drives see their heartbeat stop).
  struct CloseBoard {
    const BoardOps& board;
    ~CloseBoard() { board.close(); }
  } close_board{board};
  hal::Hal hal;
  const int open_code = board.open(config, options, &hal, &error);
  if (open_code != kExitDone) return fail(open_code, error);

  FirmwareConfig fc;
  fc.board_name = board.name;
  fc.mission_name = mission->name();
  fc.scene_name = !context.scene_name.empty() ? context.scene_name : options.scene_path.empty() ? board.name : options.scene_path;
  fc.seed = context.seed;
  fc.camera_fps = context.camera_fps;
  fc.enable_timeout_s = config.enable_timeout_s;
  fc.max_time_s = options.max_time_s;
  fc.realtime = realtimeRequest(config);
  fc.trap_fp = options.trap_fp;
  fc.keep_serving = hal.console != nullptr;
  fc.quiet = options.quiet;
  fc.out_dir = options.out_dir;
  fc.record_dir = options.record_dir;
  fc.limits = config.limits;
  fc.simulation = board.simulation;
  fc.signals = &stopSignals();
  if (!options.quiet)
    std::fprintf(stderr, "vgfc: board %s, mission %s, %d Hz%s%s\n", board.name, mission->name(), config.rate_hz,
                 hal.console ? ", console on " : "", hal.console ? hal.console->name() : "");
  int code = kExitDone;
  {
    auto fw = std::make_unique<Firmware>(hal, mission, &params, fc);
    code = fw->init(&error);
    if (code != kExitDone) {
      board.close();
      return fail(code, error);
    }
    code = fw->run();
    if (!options.quiet || code != kExitDone)
      std::fprintf(stderr, "vgfc: %s (exit %d)\n", fw->message().empty() ? toString(fw->outcome()) : fw->message().c_str(),
                   code);
  }
  return code;
}

}  // namespace vgfc::firmware
