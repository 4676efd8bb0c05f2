// What a board (board/<name>/) gives the firmware: its name, its compiled-in board file, and
// the functions that open and close its devices. board/<name>/*.cpp defines vgfc::board::ops();
// that is the only place where HAL implementations are wired together (DESIGN 3).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "firmware/board_config.hpp"
#include "firmware/mission.hpp"
#include "firmware/options.hpp"
#include "hal/hal.hpp"

namespace vgfc::firmware {

struct BoardOps {
  const char* name = "";
  const char* board_file = "{}";  // the board file (JSON) built into the firmware
  // Init only: opens the devices the config describes into *hal. Returns 0, or kExitBadInput /
  // kExitDeviceMissing with the reason (every missing device named) in *message.
  int (*open)(const BoardConfig& config, const Options& options, hal::Hal* hal, std::string* message) = nullptr;
  // Releases the devices (the drives are already disabled). Safe to call after a failed open.
  void (*close)() = nullptr;
  // --dump-scene: prints the effective scene (boards with a simulated cell). Null: no scene.
  int (*dump_scene)(const Options& options, std::string* message) = nullptr;
  // Init only, before the mission's init (boards with a simulated cell): reads the scene and
  // sets what it decides for the controller: config->rate_hz (the loop), and the context's
  // rate_hz, force_ref_n, seed and scene_name. Returns 0 or kExitBadInput with the reason.
  int (*prepare)(const Options& options, BoardConfig* config, MissionContext* context, std::string* message) = nullptr;
  // Every tick, the mission's phase (MissionOutput::phase, a static string; "" when no mission
  // runs). Must not allocate or block. Null: the board does not care (the real cell).
  void (*on_phase)(const char* phase) = nullptr;
  // After the loop, after the mission's summarize(): the board adds its own keys to
  // summary.json (the sim board: the truth-based measures, and board.pgm in the run directory).
  void (*summarize)(nlohmann::json* summary) = nullptr;
};

}  // namespace vgfc::firmware

namespace vgfc::board {
const firmware::BoardOps& ops();
}  // namespace vgfc::board
