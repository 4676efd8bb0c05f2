// A recorded frame sequence: the one layout of `vgfc --record DIR` (firmware/frame_recorder,
// both cameras, written while the loop runs) and `vgfc-camera --out DIR` (one camera, as
// camera 1), replayed by the vision tools (`vgfc-track DIR/cam1`):
//   DIR/cam<k>/<sequence>.pgm   camera k's frames (k = 1, 2), the camera's frame number in eight
//                               digits (so that file-name order is capture order), 8-bit PGM
//   DIR/frames.csv              camera,sequence,stamp_ns,t_s,file: one line per frame, in the
//                               order they were written
// `sequence` is the camera's frame number (a gap is frames the camera produced that are not in
// the recording), `stamp_ns` the capture time on the board's monotonic clock, `t_s` the time
// since the run (or the grab) began, `file` the frame's path relative to DIR. Bad input is an
// IoError naming the file and the line. The line and name formatting is allocation-free (the
// recorder's service thread uses it after the seal); the rest is init-time and host code.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "base/image.hpp"

namespace vgfc::io {

struct FrameRecord {
  int camera = 1;  // 1 or 2
  std::uint32_t sequence = 0;
  std::int64_t stamp_ns = 0;
  double t_s = 0.0;
  std::string file;  // "cam1/00000042.pgm", relative to DIR
};

extern const char* const kFramesHeader;  // "camera,sequence,stamp_ns,t_s,file"
constexpr int kMaxRecordedCameras = 2;

// "cam1/00000042.pgm" into buf (snprintf's return value).
int formatFrameFile(char* buf, std::size_t n, int camera, std::uint32_t sequence);
// One line of frames.csv, "\n" included (snprintf's return value; microseconds in t_s).
int formatFrameLine(char* buf, std::size_t n, int camera, std::uint32_t sequence, std::int64_t stamp_ns, double t_s);
std::string frameFile(int camera, std::uint32_t sequence);

std::string encodeFramesCsv(const std::vector<FrameRecord>& frames);
// Checks the header, the fields (camera 1 or 2), each file name against its camera and sequence
// and that a camera's sequence numbers increase.
std::vector<FrameRecord> parseFramesCsv(const std::string& text, const std::string& name);
// DIR/frames.csv (not the images).
std::vector<FrameRecord> readFrameSequence(const std::string& dir);

// Writes a recording after the fact (vgfc-camera: the frames were held in memory during the
// grab) into DIR.partial, renamed to DIR by commit(), so DIR is complete or absent.
class FrameSequenceWriter {
 public:
  // DIR must not exist yet (a recording never mixes with an older one).
  FrameSequenceWriter(const std::string& dir, int cameras);
  ~FrameSequenceWriter();  // removes DIR.partial unless commit() was called
  FrameSequenceWriter(const FrameSequenceWriter&) = delete;
  FrameSequenceWriter& operator=(const FrameSequenceWriter&) = delete;

  // Camera 1 or 2; a camera's sequence numbers must increase.
  void add(int camera, const GrayView& image, std::uint32_t sequence, std::int64_t stamp_ns, double t_s);
  void commit();
  int count() const { return static_cast<int>(frames_.size()); }

 private:
  std::string dir_, partial_;
  int cameras_;
  std::vector<FrameRecord> frames_;
  bool committed_ = false;
};

}  // namespace vgfc::io
