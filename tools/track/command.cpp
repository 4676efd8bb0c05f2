#include "tools/track/command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "base/args.hpp"
#include "io/error.hpp"
#include "io/file.hpp"
#include "mission/draw/draw_config.hpp"
#include "tools/track/overlay.hpp"
#include "tools/track/replay.hpp"
#include "tools/track/sequence.hpp"

namespace vgfc::track {

namespace {

const char* const kUsage =
    "usage: vgfc-track SEQ -o tracks.csv (--init \"u,v;u,v;...\" | --init-file FILE)\n"
    "                  [--polarity dark|light|auto] [--fps F] [--window N] [--tracker auto|draw]\n"
    "                  [--overlay DIR [--overlay-every N]] [--timing]\n";

struct Args {
  std::string sequence, output, init, init_file, overlay_dir;
  int overlay_every = 1;
  bool timing = false;
  bool draw_tracker = false;
  ReplaySettings replay;
};

bool number(const char* v, double* out) {
  char* end = nullptr;
  *out = std::strtod(v, &end);
  return end != v && *end == '\0' && std::isfinite(*out);
}

bool integer(const char* v, int* out) {
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  if (end == v || *end != '\0' || x < INT32_MIN || x > INT32_MAX) return false;
  *out = static_cast<int>(x);
  return true;
}

bool parseArgs(int argc, const char* const* argv, Args* a, std::string* why) {
  for (ArgWalker args(argc, argv); args.next();) {
    const std::string& s = args.arg();
    const auto value = [&] { return args.value(why); };
    const char* v = nullptr;
    if (s == "-o") {
      if (!(v = value())) return false;
      a->output = v;
    } else if (s == "--init") {
      if (!(v = value())) return false;
      a->init = v;
    } else if (s == "--init-file") {
      if (!(v = value())) return false;
      a->init_file = v;
    } else if (s == "--polarity") {
      if (!(v = value())) return false;
      if (std::strcmp(v, "dark") == 0) a->replay.polarity = PolarityChoice::kDark;
      else if (std::strcmp(v, "light") == 0) a->replay.polarity = PolarityChoice::kLight;
      else if (std::strcmp(v, "auto") == 0) a->replay.polarity = PolarityChoice::kAuto;
      else return *why = std::string("--polarity: expected dark, light or auto, got '") + v + "'", false;
    } else if (s == "--fps") {
      if (!(v = value())) return false;
      if (!number(v, &a->replay.fps) || !(a->replay.fps > 0.0) || a->replay.fps > 10000.0)
        return *why = std::string("--fps: expected a frame rate in (0, 10000] per second, got '") + v + "'", false;
    } else if (s == "--window") {
      if (!(v = value())) return false;
      if (!integer(v, &a->replay.window_size) || a->replay.window_size < 3 || a->replay.window_size > kMaxWindowSide ||
          a->replay.window_size % 2 == 0)
        return *why = std::string("--window: expected an odd size from 3 to ") + std::to_string(kMaxWindowSide) +
                      " pixels, got '" + v + "'",
               false;
    } else if (s == "--tracker") {
      if (!(v = value())) return false;
      if (std::strcmp(v, "auto") == 0) a->draw_tracker = false;
      else if (std::strcmp(v, "draw") == 0) a->draw_tracker = true;
      else return *why = std::string("--tracker: expected auto or draw, got '") + v + "'", false;
    } else if (s == "--overlay") {
      if (!(v = value())) return false;
      a->overlay_dir = v;
    } else if (s == "--overlay-every") {
      if (!(v = value())) return false;
      if (!integer(v, &a->overlay_every) || a->overlay_every < 1)
        return *why = std::string("--overlay-every: expected a positive number of frames, got '") + v + "'", false;
    } else if (s == "--timing") {
      a->timing = true;
    } else if (!s.empty() && s[0] == '-') {
      return *why = "unknown option '" + s + "'", false;
    } else if (a->sequence.empty()) {
      a->sequence = s;
    } else {
      return *why = "unexpected argument '" + s + "'", false;
    }
  }
  if (a->sequence.empty()) return *why = "no SEQ (a directory of images) given", false;
  if (a->output.empty()) return *why = "no output file given (-o tracks.csv)", false;
  if (a->init.empty() == a->init_file.empty()) return *why = "give the first frame's features with --init or --init-file (one of them)", false;
  return true;
}

// "u,v;u,v;..." or, from a file, one "u,v" (or "u v") a line, '#' comments and blank lines
// skipped. `name` is used in messages.
std::vector<Vec2> parsePoints(const std::string& text, char separator, const std::string& name) {
  std::vector<Vec2> points;
  std::istringstream in(text);
  std::string item;
  int line = 0;
  while (std::getline(in, item, separator)) {
    ++line;
    if (const auto hash = item.find('#'); hash != std::string::npos) item.erase(hash);
    if (item.find_first_not_of(" \t\r") == std::string::npos) {
      if (separator == '\n') continue;
      throw io::IoError(name + ": empty point " + std::to_string(line) + " (expected u,v)");
    }
    std::replace(item.begin(), item.end(), ',', ' ');
    std::istringstream p(item);
    double u = 0, v = 0;
    std::string rest;
    if (!(p >> u >> v) || (p >> rest) || !std::isfinite(u) || !std::isfinite(v))
      throw io::IoError(name + (separator == '\n' ? ":" + std::to_string(line) : " point " + std::to_string(line)) +
                        ": expected 'u,v' in pixels, got '" + item + "'");
    points.emplace_back(u, v);
  }
  if (points.empty()) throw io::IoError(name + ": no point given");
  return points;
}

double threadCpuUs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

}  // namespace

int runTrackCommand(int argc, const char* const* argv, std::ostream& out, std::ostream& log) {
  Args args;
  std::string why;
  if (!parseArgs(argc, argv, &args, &why)) {
    log << "vgfc-track: " << why << "\n" << kUsage;
    return 2;
  }
  try {
    const std::vector<Vec2> init = args.init.empty() ? parsePoints(io::readFile(args.init_file), '\n', args.init_file)
                                                     : parsePoints(args.init, ';', "--init");
    if (args.draw_tracker) {
      args.replay.use_config = true;
      args.replay.config = mission::draw::defaultDrawConfig().dot_tracking;
    }
    const std::vector<std::string> files = listSequence(args.sequence);
    if (!args.overlay_dir.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(args.overlay_dir, ec);
      if (ec) throw io::IoError(args.overlay_dir + ": cannot create the overlay directory (" + ec.message() + ")");
    }
    Replay replay;
    std::ostringstream csv;
    csv << "frame,file,id,u,v,area,status\n";
    std::vector<double> times;
    times.reserve(files.size());
    for (std::size_t f = 0; f < files.size(); ++f) {
      const SequenceImage image = readSequenceImage(files[f]);
      if (f == 0) {
        const std::string bad = replay.start(image.view(), init, args.replay);
        if (!bad.empty()) throw io::IoError(files[f] + ": " + bad);
        log << "vgfc-track: " << files.size() << " frames, " << init.size() << " features, "
            << toString(replay.config().blob.polarity) << " blobs, window " << replay.config().blob.window_size
            << " px\n";
      } else {
        const double t0 = threadCpuUs();
        replay.step(image.view());
        times.push_back(threadCpuUs() - t0);
      }
      const std::string name = std::filesystem::path(files[f]).filename().string();
      for (int i = 0; i < replay.count(); ++i) {
        const FeatureState& s = replay.feature(i);
        char row[160];
        std::snprintf(row, sizeof row, "%zu,%s,%d,%.4f,%.4f,%d,%s\n", f, name.c_str(), i, s.uv.x(), s.uv.y(), s.area_px,
                      toString(s.status));
        csv << row;
      }
      if (!args.overlay_dir.empty() && f % static_cast<std::size_t>(args.overlay_every) == 0)
        writeOverlay((std::filesystem::path(args.overlay_dir) / (std::filesystem::path(name).stem().string() + ".png")).string(),
                     image.view(), replay);
    }
    io::writeFileAtomic(args.output, csv.str());
    int lost = 0;
    for (int i = 0; i < replay.count(); ++i) lost += replay.feature(i).status == FeatureState::Status::kLost;
    if (args.timing && !times.empty()) {
      std::vector<double> s = times;
      std::sort(s.begin(), s.end());
      double mean = 0;
      for (double t : s) mean += t;
      mean /= static_cast<double>(s.size());
      char line[200];
      std::snprintf(line, sizeof line,
                    "tracking time per frame (extraction and filter, thread CPU time, %zu frames): mean %.2f us, "
                    "median %.2f us, max %.2f us\n",
                    s.size(), mean, s[s.size() / 2], s.back());
      out << line;
    }
    if (lost > 0) {
      log << "vgfc-track: " << lost << " of " << replay.count() << " features lost; " << args.output << " written\n";
      return 1;
    }
    return 0;
  } catch (const io::IoError& e) {
    log << "vgfc-track: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace vgfc::track
