#include "firmware/options.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>

namespace vgfc::firmware {

bool parseSeed(const std::string& text, std::uint64_t* seed) {
  // Digits only: strtoull would take " -1" as 2^64 - 1 and wrap.
  if (text.empty() || text.size() > 16 || text.find_first_not_of("0123456789") != std::string::npos) return false;
  const std::uint64_t v = std::strtoull(text.c_str(), nullptr, 10);
  if (v > kMaxSeed) return false;
  *seed = v;
  return true;
}

const char* usage() {
  return "usage: vgfc [--mission NAME] [--scene FILE] [--calib FILE] [--out DIR] [--seed N] [--realtime]\n"
         "            [--console none|stdio|pty|serial] [--trap-fp] [--max-time S] [--dump-scene]\n"
         "            [--board FILE] [--param NAME=VALUE]... [--record DIR] [--force] [--quiet] [--check-realtime] [--version] [--help]\n";
}

const char* help() {
  return "Usage: vgfc [OPTION]...\n"
         "The vision-guided force controller: boots the board it was built for, opens its devices and\n"
         "runs a mission in a statically allocated real-time loop (docs/firmware.md).\n"
         "\n"
         "Options:\n"
         "  --mission NAME          the mission: draw (the default), calibrate or hold\n"
         "  --calib FILE            the rig's calibration (calib.json from vgfc-calibrate)\n"
         "  --out DIR               write telemetry.csv, summary.json and the fault records into DIR\n"
         "  --board FILE            the board file to use instead of the built-in one\n"
         "  --param NAME=VALUE      set a parameter at boot, after the board file (repeatable)\n"
         "  --console KIND          the diagnostic console: none, stdio, pty or serial (the board\n"
         "                          file's console_serial)\n"
         "  --max-time S            stop the mission after S seconds (exit 1)\n"
         "  --trap-fp               trap invalid, divide-by-zero and overflow in the loop\n"
         "  --record DIR            save every frame the cameras deliver into DIR (PGM, frames.csv)\n"
         "  --quiet                 no progress lines on stderr\n"
         "  --check-realtime        only report what the real-time set-up the board file asks for\n"
         "                          gets here (scheduler, locked memory, CPUs, kernel, timer slack,\n"
         "                          clock source), then exit: 0 granted, 3 refused\n"
         "  --scene FILE            simulated cell: the scene (docs/simulator.md)\n"
         "  --seed N                simulated cell: the seed of its noise\n"
         "  --realtime              simulated cell: pace simulated time to the wall clock\n"
         "  --dump-scene            simulated cell: print the effective scene and exit\n"
         "  --version               print the version and exit\n"
         "  --help                  print this help and exit\n"
         "\n"
         "Exit status:\n"
         "  0   the mission is done\n"
         "  1   the mission failed, was stopped or ran out of time; the robot stopped safely\n"
         "  2   a bad command line, board file, parameter or input file (the message names it)\n"
         "  3   a device is missing or refused, or real time is refused where the board requires it\n"
         "  4   the emergency stop tripped\n"
         "  5   stopped by a signal (SIGINT, SIGTERM, SIGHUP): the controlled stop, the robot at rest\n";
}

bool parseOptions(int argc, const char* const* argv, Options* out, std::string* error) {
  Options o;
  auto value = [&](int* i, const char* name, std::string* v) {
    if (*i + 1 >= argc || argv[*i + 1][0] == '\0') {
      *error = std::string(name) + ": expected a value";
      return false;
    }
    *v = argv[++*i];
    return true;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    std::string v;
    if (a == "--mission") {
      if (!value(&i, "--mission", &o.mission)) return false;
    } else if (a == "--scene") {
      if (!value(&i, "--scene", &o.scene_path)) return false;
    } else if (a == "--calib") {
      if (!value(&i, "--calib", &o.calib_path)) return false;
    } else if (a == "--out") {
      if (!value(&i, "--out", &o.out_dir)) return false;
    } else if (a == "--record") {
      if (!value(&i, "--record", &o.record_dir)) return false;
    } else if (a == "--board") {
      if (!value(&i, "--board", &o.board_path)) return false;
    } else if (a == "--seed") {
      if (!value(&i, "--seed", &v)) return false;
      if (!parseSeed(v, &o.seed)) {
        *error = "--seed: expected an integer from 0 to " + std::to_string(kMaxSeed) + " in decimal digits, got '" + v + "'";
        return false;
      }
      o.seed_given = true;
    } else if (a == "--max-time") {
      if (!value(&i, "--max-time", &v)) return false;
      char* end = nullptr;
      const double s = std::strtod(v.c_str(), &end);
      if (*end != '\0' || !std::isfinite(s) || s <= 0.0) {
        *error = "--max-time: expected a positive number of seconds, got '" + v + "'";
        return false;
      }
      o.max_time_s = s;
    } else if (a == "--console") {
      if (!value(&i, "--console", &v)) return false;
      if (v == "none") o.console = ConsoleKind::kNone;
      else if (v == "stdio") o.console = ConsoleKind::kStdio;
      else if (v == "pty") o.console = ConsoleKind::kPty;
      else if (v == "serial") o.console = ConsoleKind::kSerial;
      else {
        *error = "--console: expected none, stdio, pty or serial, got '" + v + "'";
        return false;
      }
    } else if (a == "--param") {
      if (!value(&i, "--param", &v)) return false;
      const auto eq = v.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == v.size()) {
        *error = "--param: expected NAME=VALUE, got '" + v + "'";
        return false;
      }
      o.params.emplace_back(v.substr(0, eq), v.substr(eq + 1));
    } else if (a == "--realtime") {
      o.realtime = true;
    } else if (a == "--trap-fp") {
      o.trap_fp = true;
    } else if (a == "--dump-scene") {
      o.dump_scene = true;
    } else if (a == "--force") {
      o.force = true;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--version") {
      o.version = true;
    } else if (a == "--check-realtime") {
      o.check_realtime = true;
    } else {
      *error = "unknown option '" + a + "'";
      return false;
    }
  }
  *out = std::move(o);
  return true;
}

}  // namespace vgfc::firmware
