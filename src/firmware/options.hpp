// The firmware's command line (docs/firmware.md):
//   vgfc [--mission NAME] [--scene FILE] [--calib FILE] [--out DIR] [--seed N] [--realtime]
//        [--console none|stdio|pty] [--trap-fp] [--max-time S] [--dump-scene]
// and, added (docs/firmware.md): [--board FILE] (replace the compiled-in board file),
// [--param NAME=VALUE]... (set a parameter at boot), [--record DIR] (save the cameras' frames),
// [--force] (empty a used --out first), [--quiet] (no progress on stderr), [--check-realtime]
// (the real-time start-up report alone), [--version], [--help]. Parsing is init-only and allocates.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace vgfc::firmware {

enum class ConsoleKind { kNone, kStdio, kPty, kSerial };

struct Options {
  std::string mission;  // empty: the default mission
  std::string scene_path;
  std::string calib_path;
  std::string out_dir;
  std::string record_dir;
  std::uint64_t seed = 1;
  bool seed_given = false;
  bool realtime = false;
  ConsoleKind console = ConsoleKind::kNone;
  bool trap_fp = false;
  double max_time_s = 0.0;  // 0: no limit
  bool dump_scene = false;
  std::string board_path;
  std::vector<std::pair<std::string, std::string>> params;
  bool force = false;
  bool quiet = false;
  bool help = false;
  bool version = false;
  bool check_realtime = false;
};

// The largest --seed: a scene file's seed is a JSON number, exact to 2^53 (docs/simulator.md),
// so every seed the firmware takes is one --dump-scene writes and reads back.
constexpr std::uint64_t kMaxSeed = std::uint64_t{1} << 53;
// A seed in decimal digits, 0..kMaxSeed; false otherwise (" -1", "1e3", "0x10", 2^64 - 1).
bool parseSeed(const std::string& text, std::uint64_t* seed);

// Returns false with a message naming the option and what it expected.
bool parseOptions(int argc, const char* const* argv, Options* out, std::string* error);
const char* usage();
// --help: the usage, every option and the exit codes (the man page is made from it).
const char* help();

}  // namespace vgfc::firmware
