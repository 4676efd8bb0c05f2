// What a board (board/<name>/) gives the firmware: its name, its compiled-in board file, and
// the functions that open and close its devices. board/<name>/*.cpp defines vgfc::board::ops();
// that is the only place where HAL implementations are wired together (DESIGN 3).
#pragma once

#include <string>

#include "firmware/board_config.hpp"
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
};

}  // namespace vgfc::firmware

namespace vgfc::board {
const firmware::BoardOps& ops();
}  // namespace vgfc::board
