#include "tools/camera/command.hpp"

#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/args.hpp"
#include "base/heap.hpp"
#include "hal/cameras/camera_set.hpp"
#include "hal/common/board_config.hpp"
#include "hal/platform.hpp"
#include "hal/posix/posix_platform.hpp"
#include "io/board_file.hpp"
#include "io/error.hpp"
#include "io/file.hpp"
#include "io/frame_sequence.hpp"
#include "robot/irb2000.hpp"
#include "tools/camera/grab_stats.hpp"

namespace vgfc::tools {
namespace {

using nlohmann::json;

const char* const kUsage =
    "usage: vgfc-camera --list\n"
    "       vgfc-camera CAMERA --frames N [--out DIR] [--board FILE] [--fps F] [--width W] [--height H]\n"
    "                   [--format PIXELFORMAT] [--exposure-us US] [--gain G] [--trigger free|software|hardware]\n"
    "                   [--timeout-ms MS]\n";

const char* const kHelp =
    "\n"
    "Camera bring-up: lists the cameras every backend sees, or grabs N frames from one through the\n"
    "same code the firmware runs and reports the rate, the timestamp jitter and the frames dropped.\n"
    "\n"
    "CAMERA      aravis:ID     a GenICam camera (GigE Vision, USB3 Vision) by its device id, serial,\n"
    "                          MAC or IPv4 address, as --list shows it\n"
    "            dc1394:GUID   an IIDC FireWire camera (\"dc1394:0x0800460200000001\")\n"
    "            1, 2          camera 1 or 2 of the board file given with --board\n"
    "--frames N  frames to grab (1..100000), held in memory during the grab (at most 2048 MiB)\n"
    "--out DIR   write them into DIR (which must not exist) as vgfc --record does, as camera 1:\n"
    "            DIR/cam1/<sequence>.pgm and DIR/frames.csv (camera,sequence,stamp_ns,t_s,file);\n"
    "            vgfc-track DIR/cam1 replays them\n"
    "--board F   take the camera's settings from board file F (camera 1 or 2, or the entry with\n"
    "            the same backend and id); the options below override them\n"
    "--fps, --width, --height, --format (a PFNC name: Mono8, Mono16, BayerRG8, ..., YUV422_8_UYVY),\n"
    "--exposure-us, --gain, --trigger, --timeout-ms (no frame for this long: the camera is lost)\n"
    "            the board file's keys fps, width, height, pixel_format, exposure_us, gain, trigger,\n"
    "            frame_timeout_ms (docs/hal.md); without a board file: 320x240 Mono8 at 30 fps\n"
    "\n"
    "Exit 0 every frame came; 1 the camera failed during the grab (the frames that came are still\n"
    "written); 2 bad command line or settings; 3 the camera is absent or refused (--list: none found).\n";

struct Args {
  bool list = false, help = false;
  std::string camera, out, board;
  long frames = 0;
  json overrides = json::object();  // board-file keys set on the command line
};

bool parseArgs(int argc, const char* const* argv, Args* a, std::string* why) {
  struct Setting {
    const char* option;
    const char* key;
    bool text;
  };
  static constexpr Setting kSettings[] = {
      {"--fps", "fps", false},           {"--width", "width", false},          {"--height", "height", false},
      {"--format", "pixel_format", true}, {"--exposure-us", "exposure_us", false}, {"--gain", "gain", false},
      {"--trigger", "trigger", true},     {"--timeout-ms", "frame_timeout_ms", false}};
  for (ArgWalker args(argc, argv); args.next();) {
    const std::string& s = args.arg();
    const auto value = [&] { return args.value(why); };
    const Setting* setting = nullptr;
    for (const Setting& k : kSettings)
      if (s == k.option) setting = &k;
    if (s == "--list") {
      a->list = true;
    } else if (s == "--help" || s == "-h") {
      a->help = true;
    } else if (s == "--frames" || s == "--out" || s == "--board") {
      const char* v = value();
      if (v == nullptr) return false;
      if (s == "--out") a->out = v;
      if (s == "--board") a->board = v;
      if (s == "--frames") {
        char* end = nullptr;
        a->frames = std::strtol(v, &end, 10);
        if (*v == '\0' || *end != '\0' || a->frames < 1 || a->frames > 100000)
          return *why = std::string("--frames: expected an integer in [1, 100000], got '") + v + "'", false;
      }
    } else if (setting != nullptr) {
      const char* v = value();
      if (v == nullptr) return false;
      if (setting->text) {
        a->overrides[setting->key] = v;
      } else {
        char* end = nullptr;
        const double x = std::strtod(v, &end);
        if (*v == '\0' || *end != '\0' || !std::isfinite(x))
          return *why = s + ": expected a number, got '" + v + "'", false;
        if (x == std::floor(x) && std::fabs(x) < 1e15) a->overrides[setting->key] = static_cast<long long>(x);
        else a->overrides[setting->key] = x;
      }
    } else if (!s.empty() && s[0] == '-') {
      return *why = "unknown option '" + s + "'", false;
    } else if (a->camera.empty()) {
      a->camera = s;
    } else {
      return *why = "unexpected argument '" + s + "'", false;
    }
  }
  if (a->help || a->list) return true;
  if (a->camera.empty()) return *why = "no CAMERA given (aravis:ID, dc1394:GUID, or 1 or 2 with --board)", false;
  if (a->frames == 0) return *why = "no --frames N given", false;
  return true;
}

// The camera's settings: the board file's entry (if any), the command line's on top, checked
// as a board-file entry. Exit code 0, or 2 with *why.
int cameraSettings(const Args& a, int* index, hal::CameraConfig* config, std::string* why) {
  json entry;
  *index = 0;
  const bool numbered = a.camera == "1" || a.camera == "2";
  const std::size_t colon = a.camera.find(':');
  if (!numbered && (colon == std::string::npos || colon == 0 || colon + 1 == a.camera.size())) {
    *why = "CAMERA: expected aravis:ID, dc1394:GUID, 1 or 2, got '" + a.camera + "'";
    return 2;
  }
  if (numbered && a.board.empty()) {
    *why = "CAMERA " + a.camera + " is a camera of a board file: give it with --board FILE";
    return 2;
  }
  const std::string backend = numbered ? "" : a.camera.substr(0, colon), id = numbered ? "" : a.camera.substr(colon + 1);
  if (!a.board.empty()) {
    std::string text;
    try {
      text = io::readFile(a.board);
    } catch (const io::IoError& e) {
      *why = e.what();
      return 2;
    }
    hal::BoardConfig board;
    if (!io::parseBoardConfig(text, a.board, irb2000Limits(), &board, why)) return 2;
    if (numbered) {
      if (!board.cameras_given) {
        *why = a.board + ": gives no cameras";
        return 2;
      }
      *index = a.camera == "1" ? 0 : 1;
      entry = json::parse(text)["cameras"][static_cast<std::size_t>(*index)];
    } else if (board.cameras_given) {
      for (const json& c : json::parse(text)["cameras"])
        if (c.value("backend", "") == backend && c.value("id", "") == id) entry = c;
    }
  }
  if (entry.is_null()) entry = {{"backend", backend}, {"id", id}};
  for (auto it = a.overrides.begin(); it != a.overrides.end(); ++it) entry[it.key()] = it.value();
  return io::parseCameraConfig(entry.dump(), a.camera, config, why) ? 0 : 2;
}

void sleepMs(int ms) {
  const timespec d{0, static_cast<long>(ms) * 1'000'000};
  nanosleep(&d, nullptr);
}

hal::TimeNs monotonicNow() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<hal::TimeNs>(t.tv_sec) * hal::kNsPerS + t.tv_nsec;
}

int list(std::ostream& out, std::ostream& log) {
  hal::CameraSet set;
  std::vector<hal::CameraListing> cameras;
  std::vector<std::string> notes;
  set.list(&cameras, &notes);
  for (const hal::CameraListing& c : cameras) out << c.name << "  " << c.description << "\n";
  for (const std::string& n : notes) log << "vgfc-camera: " << n << "\n";
  return cameras.empty() ? 3 : 0;
}

}  // namespace

int runCameraCommand(int argc, const char* const* argv, std::ostream& out, std::ostream& log) {
  Args a;
  std::string why;
  if (!parseArgs(argc, argv, &a, &why)) {
    log << "vgfc-camera: " << why << "\n" << kUsage;
    return 2;
  }
  if (a.help) {
    out << kUsage << kHelp;
    return 0;
  }
  if (a.list) return list(out, log);
  int index = 0;
  hal::CameraConfig config;
  if (const int code = cameraSettings(a, &index, &config, &why); code != 0) {
    log << "vgfc-camera: " << why << "\n";
    return code;
  }
  std::error_code ec;
  if (!a.out.empty() && std::filesystem::exists(a.out, ec)) {
    log << "vgfc-camera: --out " << a.out << ": already exists (frames are written into a new directory)\n";
    return 2;
  }

  // Memory for every frame before the camera starts (it streams from open() on), touched now so
  // that the grab loop takes no page faults: bounded, so that a long grab is refused, not swapped.
  const auto n = static_cast<std::size_t>(a.frames);
  const std::size_t frame_bytes = static_cast<std::size_t>(config.width) * static_cast<std::size_t>(config.height);
  constexpr std::size_t kMaxHeldMiB = 2048;
  if (n * frame_bytes > kMaxHeldMiB << 20) {
    log << "vgfc-camera: --frames " << n << " of " << config.width << "x" << config.height << " would hold "
        << (n * frame_bytes >> 20) << " MiB in memory during the grab (at most " << kMaxHeldMiB << " MiB): grab fewer\n";
    return 2;
  }
  std::vector<std::uint8_t> pixels(n * frame_bytes);
  std::vector<std::uint32_t> sequences(n);
  std::vector<std::int64_t> stamps(n);

  hal::CameraSet set;
  hal::Camera* camera = set.open(index, config, &why);
  if (camera == nullptr) {
    log << "vgfc-camera: " << why << "\n";
    return 3;
  }
  hal::AravisCamera* genicam = set.aravis(index);
  const bool iidc = config.backend == hal::CameraBackend::kDc1394;
  const char* started_by = iidc || config.trigger == hal::CameraTrigger::kFreeRun ? "free-running"
                           : config.trigger == hal::CameraTrigger::kSoftware     ? "software-triggered"
                                                                                 : "hardware-triggered";
  out << "camera " << a.camera << ": " << (genicam != nullptr ? genicam->description() : "IIDC camera " + config.id) << ", "
      << config.width << "x" << config.height << " " << (iidc ? "YUV422" : toString(config.pixel_format)) << ", "
      << started_by << " at " << config.fps << " fps" << std::endl;  // before the grab, also into a pipe

  // The grab loop: nothing but grab(), a copy into that memory, release(); at the loop's
  // real-time priority where the system allows, as the firmware's loop on a real-time board
  // (on a loaded machine a normal thread misses frames that a real-time one takes).
  hal::PosixPlatform platform;
  const hal::RealtimeResult realtime = platform.makeThreadRealtime(hal::kPriorityLoop);
  const hal::TimeNs timeout_ns = static_cast<hal::TimeNs>(config.frame_timeout_ms) * hal::kNsPerMs;
  std::size_t got = 0;
  bool failed = false, silent = false;
  const std::uint64_t library_before = heap::libraryAllocations();
  const heap::Probe probe;
  hal::TimeNs last_frame = monotonicNow();
  while (got < n) {
    hal::Frame f;
    const hal::CameraStatus s = camera->grab(&f);
    if (s == hal::CameraStatus::kNewFrame) {
      std::uint8_t* dst = pixels.data() + got * frame_bytes;
      for (int y = 0; y < f.image.height && y < config.height; ++y)
        std::memcpy(dst + static_cast<std::size_t>(y) * static_cast<std::size_t>(config.width), f.image.row(y),
                    static_cast<std::size_t>(std::min(f.image.width, config.width)));
      sequences[got] = f.sequence;
      stamps[got] = f.stamp_ns;
      ++got;
      camera->release();
      last_frame = monotonicNow();
      continue;
    }
    failed = s == hal::CameraStatus::kError;
    // A backend without a frame timeout of its own (IIDC) gets the same one here.
    silent = !failed && monotonicNow() - last_frame > timeout_ns;
    if (failed || silent) break;
    sleepMs(1);
  }
  const std::uint64_t loop_allocations = probe.count();
  const std::uint64_t library_allocations = heap::libraryAllocations() - library_before;
  std::string failure;
  if (failed) failure = genicam != nullptr && genicam->error()[0] != '\0' ? genicam->error() : "the camera failed";
  if (silent) failure = "no frame for " + std::to_string(config.frame_timeout_ms) + " ms";
  const hal::AravisStats stream = genicam != nullptr ? genicam->stats() : hal::AravisStats{};
  set.close();
  sequences.resize(got);
  stamps.resize(got);

  const GrabStats st = grabStats(sequences, stamps);
  char line[320];
  std::snprintf(line, sizeof line,
                "%zu frames in %.3f s: %.2f fps received (the camera produced %.2f fps), period %.3f ms, jitter %.3f ms rms "
                "(%.3f ms at most), %llu dropped, timestamps %s\n",
                got, st.span_s, st.rate_hz, st.camera_rate_hz, st.period_ms, st.jitter_rms_ms, st.jitter_max_ms,
                static_cast<unsigned long long>(st.dropped), st.increasing ? "strictly increasing" : "NOT increasing");
  out << line;
  out << "grab loop: " << (realtime.granted ? "" : "normal priority (") << realtime.message << (realtime.granted ? "" : ")")
      << ", " << loop_allocations << " allocations";
  if (genicam != nullptr)
    out << " (Aravis' own threads: " << library_allocations << "); stream: " << stream.delivered << " delivered, "
        << stream.incomplete << " incomplete, " << stream.rejected << " rejected, " << stream.not_taken
        << " replaced before the grab took them; stream thread "
        << (stream.realtime_stream ? "SCHED_FIFO priority " + std::to_string(hal::kPriorityCameraStream) : "at normal priority");
  out << "\n";
  if (!a.out.empty() && got > 0) {
    try {
      // The recording layout of vgfc --record, as camera 1: vgfc-track DIR/cam1 replays it.
      io::FrameSequenceWriter w(a.out, 1);
      for (std::size_t i = 0; i < got; ++i)
        w.add(1, {pixels.data() + i * frame_bytes, config.width, config.height, config.width}, sequences[i], stamps[i],
              static_cast<double>(stamps[i] - stamps[0]) * 1e-9);
      w.commit();
      out << "wrote " << got << " frames to " << a.out << "/cam1 (frames.csv)\n";
    } catch (const io::IoError& e) {
      log << "vgfc-camera: " << e.what() << "\n";
      return 2;
    }
  }
  if (!failure.empty()) {
    log << "vgfc-camera: " << a.camera << ": " << failure << " after " << got << " of " << n << " frames\n";
    return 1;
  }
  return 0;
}

}  // namespace vgfc::tools
