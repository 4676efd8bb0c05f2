#include "io/frame_sequence.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/csv.hpp"
#include "io/error.hpp"
#include "io/file.hpp"
#include "io/pgm.hpp"

namespace vgfc::io {

const char* const kFramesHeader = "camera,sequence,stamp_ns,t_s,file";

namespace {

// A frame inside DIR.partial: the directory's rename is what makes the recording complete, so
// the frames skip the atomic write's fsync (about 15 ms each on this project's disks).
void writeFrame(const std::string& path, const GrayView& image) {
  const std::string bytes = encodePgm(image);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw IoError(path + ": cannot write the frame: " + std::strerror(errno));
}

std::string cameraDir(int camera) { return "cam" + std::to_string(camera); }

}  // namespace

int formatFrameFile(char* buf, std::size_t n, int camera, std::uint32_t sequence) {
  return std::snprintf(buf, n, "cam%d/%08u.pgm", camera, sequence);
}

int formatFrameLine(char* buf, std::size_t n, int camera, std::uint32_t sequence, std::int64_t stamp_ns, double t_s) {
  char file[32];
  formatFrameFile(file, sizeof file, camera, sequence);
  return std::snprintf(buf, n, "%d,%u,%lld,%.6f,%s\n", camera, sequence, static_cast<long long>(stamp_ns), t_s, file);
}

std::string frameFile(int camera, std::uint32_t sequence) {
  char buf[32];
  formatFrameFile(buf, sizeof buf, camera, sequence);
  return buf;
}

std::string encodeFramesCsv(const std::vector<FrameRecord>& frames) {
  std::string out = std::string(kFramesHeader) + "\n";
  char line[160];
  for (const FrameRecord& f : frames) {
    formatFrameLine(line, sizeof line, f.camera, f.sequence, f.stamp_ns, f.t_s);
    out += line;
  }
  return out;
}

std::vector<FrameRecord> parseFramesCsv(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  auto where = [&] { return name + ":" + std::to_string(line_no); };
  if (!std::getline(in, line)) throw IoError(name + ": empty file (expected the header " + kFramesHeader + ")");
  ++line_no;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != kFramesHeader) throw IoError(where() + ": expected the header '" + kFramesHeader + "', found '" + line + "'");
  std::vector<FrameRecord> frames;
  std::array<std::int64_t, kMaxRecordedCameras + 1> last_sequence;
  last_sequence.fill(-1);
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (line.back() == '\r') line.pop_back();
    const std::vector<std::string> f = splitCsvLine(line);
    if (f.size() != 5) throw IoError(where() + ": expected 5 comma-separated fields, found " + std::to_string(f.size()));
    auto integer = [&](const std::string& s, const char* field, long long lo, long long hi) {
      char* end = nullptr;
      errno = 0;
      const long long v = std::strtoll(s.c_str(), &end, 10);
      if (s.empty() || *end != '\0' || errno == ERANGE || v < lo || v > hi)
        throw IoError(where() + ": field '" + field + "' must be an integer in [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "], found '" + s + "'");
      return v;
    };
    FrameRecord r;
    r.camera = static_cast<int>(integer(f[0], "camera", 1, kMaxRecordedCameras));
    r.sequence = static_cast<std::uint32_t>(integer(f[1], "sequence", 0, 4294967295LL));
    r.stamp_ns = integer(f[2], "stamp_ns", 0, 9223372036854775807LL);
    char* end = nullptr;
    r.t_s = std::strtod(f[3].c_str(), &end);
    if (f[3].empty() || *end != '\0' || !std::isfinite(r.t_s))
      throw IoError(where() + ": field 't_s' must be a finite number of seconds, found '" + f[3] + "'");
    r.file = f[4];
    if (r.file != frameFile(r.camera, r.sequence))
      throw IoError(where() + ": file '" + r.file + "' is not camera " + f[0] + "'s frame " + f[1] + " (" +
                    frameFile(r.camera, r.sequence) + ")");
    std::int64_t& last = last_sequence[static_cast<std::size_t>(r.camera)];
    if (static_cast<std::int64_t>(r.sequence) <= last)
      throw IoError(where() + ": camera " + f[0] + "'s frame " + f[1] + " does not follow its frame " + std::to_string(last));
    last = r.sequence;
    frames.push_back(r);
  }
  return frames;
}

std::vector<FrameRecord> readFrameSequence(const std::string& dir) {
  const std::string path = dir + "/frames.csv";
  return parseFramesCsv(readFile(path), path);
}

FrameSequenceWriter::FrameSequenceWriter(const std::string& dir, int cameras)
    : dir_(dir), partial_(dir + ".partial"), cameras_(cameras) {
  namespace fs = std::filesystem;
  if (cameras < 1 || cameras > kMaxRecordedCameras) throw IoError(dir_ + ": a recording holds 1 or 2 cameras");
  std::error_code ec;
  if (fs::exists(dir_, ec)) throw IoError(dir_ + ": already exists (frames are written into a new directory)");
  fs::remove_all(partial_, ec);
  for (int k = 1; k <= cameras; ++k)
    if (!fs::create_directories(partial_ + "/" + cameraDir(k), ec))
      throw IoError(partial_ + ": cannot create the directory: " + ec.message());
}

FrameSequenceWriter::~FrameSequenceWriter() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(partial_, ec);
  }
}

void FrameSequenceWriter::add(int camera, const GrayView& image, std::uint32_t sequence, std::int64_t stamp_ns, double t_s) {
  if (camera < 1 || camera > cameras_) throw IoError(dir_ + ": no camera " + std::to_string(camera) + " in this recording");
  for (auto it = frames_.rbegin(); it != frames_.rend(); ++it)
    if (it->camera == camera) {
      if (sequence <= it->sequence)
        throw IoError(dir_ + ": camera " + std::to_string(camera) + "'s frame " + std::to_string(sequence) +
                      " does not follow its frame " + std::to_string(it->sequence));
      break;
    }
  FrameRecord r;
  r.camera = camera;
  r.sequence = sequence;
  r.stamp_ns = stamp_ns;
  r.t_s = t_s;
  r.file = frameFile(camera, sequence);
  writeFrame(partial_ + "/" + r.file, image);
  frames_.push_back(r);
}

void FrameSequenceWriter::commit() {
  writeFileAtomic(partial_ + "/frames.csv", encodeFramesCsv(frames_));
  if (std::rename(partial_.c_str(), dir_.c_str()) != 0)
    throw IoError(dir_ + ": cannot move the finished frames into place: " + std::strerror(errno));
  committed_ = true;
}

}  // namespace vgfc::io
