#include "io/dataset.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>

#include "io/csv.hpp"
#include "io/error.hpp"
#include "io/file.hpp"
#include "io/json.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::io {

const char* const kPosesHeader = "index,r11,r12,r13,r21,r22,r23,r31,r32,r33,tx,ty,tz";

calib::ChessboardTarget parseTargetJson(const std::string& text, const std::string& name) {
  const Json j = parseJson(text, name, JsonLimits{64 << 10, 4});
  const JsonWhere w{name, ""};
  const JsonObject o(j, w, {"inner_corners", "square_m"});
  const Json& ic = member(j, "inner_corners", w);
  if (!ic.is_array() || ic.size() != 2) (w / "inner_corners").fail("expected [cols, rows], got " + describe(ic));
  std::array<int, 2> cr{};
  o.integers("inner_corners", &cr, 2, 100);
  calib::ChessboardTarget t;
  t.cols = cr[0];
  t.rows = cr[1];
  t.square_m = readNumber(member(j, "square_m", w), w / "square_m");
  if (!(t.square_m > 0.0 && t.square_m < 1.0)) (w / "square_m").fail("expected a square size in metres in (0, 1)");
  return t;
}

std::string encodeTargetJson(const calib::ChessboardTarget& t) {
  Json j;
  j["inner_corners"] = {t.cols, t.rows};
  j["square_m"] = t.square_m;
  return j.dump(2) + "\n";
}

namespace {

const char* const kFieldNames[13] = {"index", "r11", "r12", "r13", "r21", "r22", "r23",
                                     "r31",   "r32", "r33", "tx",  "ty",  "tz"};

}  // namespace

std::vector<DatasetPose> parsePosesCsv(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  auto where = [&] { return name + ":" + std::to_string(line_no); };
  if (!std::getline(in, line)) throw IoError(name + ": empty file (expected the header " + kPosesHeader + ")");
  ++line_no;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != kPosesHeader) throw IoError(where() + ": expected the header '" + kPosesHeader + "', found '" + line + "'");
  std::vector<DatasetPose> poses;
  std::set<int> seen;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::vector<std::string> f = splitCsvLine(line);
    if (f.size() != 13)
      throw IoError(where() + ": expected 13 comma-separated fields, found " + std::to_string(f.size()));
    double v[13];
    for (int i = 0; i < 13; ++i) {
      const char* s = f[i].c_str();
      char* end = nullptr;
      errno = 0;
      v[i] = std::strtod(s, &end);
      if (f[i].empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v[i]))
        throw IoError(where() + ": field '" + kFieldNames[i] + "' is not a finite number ('" + f[i] + "')");
    }
    if (v[0] != std::floor(v[0]) || v[0] < 0 || v[0] > kMaxPoseIndex)
      throw IoError(where() + ": index must be an integer 0.." + std::to_string(kMaxPoseIndex) + ", found '" + f[0] + "'");
    DatasetPose p;
    p.index = static_cast<int>(v[0]);
    if (!seen.insert(p.index).second) throw IoError(where() + ": index " + f[0] + " appears twice");
    Mat3 r;
    r << v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9];
    if ((r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-4 || r.determinant() < 0)
      throw IoError(where() + ": r11..r33 are not a rotation (R^T R = I and det R = 1 to 1e-4)");
    // Kept as written when it is a rotation to rounding, so that a file written from the poses
    // reads back bit for bit (projecting again moves the last bits); else projected onto SO(3).
    const bool rotation = (r.transpose() * r - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-12;
    p.T_b_g = makePose(rotation ? r : projectToRotation(r), Vec3(v[10], v[11], v[12]));
    poses.push_back(p);
  }
  return poses;
}

std::string encodePosesCsv(const std::vector<DatasetPose>& poses) {
  std::string out = std::string(kPosesHeader) + "\n";
  char buf[64];
  for (const DatasetPose& p : poses) {
    out += std::to_string(p.index);
    const Mat3 r = p.T_b_g.linear();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        std::snprintf(buf, sizeof buf, ",%.17g", r(a, b));
        out += buf;
      }
    for (int a = 0; a < 3; ++a) {
      std::snprintf(buf, sizeof buf, ",%.17g", p.T_b_g.translation()(a));
      out += buf;
    }
    out += "\n";
  }
  return out;
}

std::string datasetImageName(int camera, int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "cam%d/%03d.pgm", camera + 1, index);
  return buf;
}

Dataset readDataset(const std::string& dir) {
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw IoError(dir + ": not a dataset directory (expected target.json, poses.csv, cam1/, cam2/)");
  Dataset d;
  d.dir = dir;
  const std::string tj = dir + "/target.json", pc = dir + "/poses.csv";
  d.target = parseTargetJson(readFile(tj, 64 << 10), tj);
  d.poses = parsePosesCsv(readFile(pc, kMaxPosesBytes), pc);
  if (d.poses.empty()) throw IoError(pc + ": no poses");
  return d;
}

PgmImage readDatasetImage(const Dataset& d, int camera, int index) {
  const std::string path = d.dir + "/" + datasetImageName(camera, index);
  PgmImage img = readPgm(path);
  if (img.width < kMinImageSide || img.height < kMinImageSide)
    throw IoError(path + ": a " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                  " image is too small for a calibration image (at least " + std::to_string(kMinImageSide) +
                  " pixels on a side)");
  return img;
}

DatasetWriter::DatasetWriter(const std::string& dir, const calib::ChessboardTarget& target)
    : dir_(dir), partial_(dir + ".partial"), target_(target) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir_, ec)) throw IoError(dir_ + ": already exists (a dataset is written into a new directory)");
  fs::remove_all(partial_, ec);
  if (!fs::create_directories(partial_ + "/cam1", ec) || !fs::create_directories(partial_ + "/cam2", ec))
    throw IoError(partial_ + ": cannot create the dataset directory: " + ec.message());
}

DatasetWriter::~DatasetWriter() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(partial_, ec);
  }
}

void DatasetWriter::add(int index, const Pose& T_b_g, const GrayView& cam1, const GrayView& cam2) {
  for (const DatasetPose& p : poses_)
    if (p.index == index) throw IoError(dir_ + ": pose index " + std::to_string(index) + " added twice");
  writePgm(partial_ + "/" + datasetImageName(0, index), cam1);
  writePgm(partial_ + "/" + datasetImageName(1, index), cam2);
  poses_.push_back({index, T_b_g});
}

void DatasetWriter::commit() {
  writeFileAtomic(partial_ + "/target.json", encodeTargetJson(target_));
  writeFileAtomic(partial_ + "/poses.csv", encodePosesCsv(poses_));
  if (std::rename(partial_.c_str(), dir_.c_str()) != 0)
    throw IoError(dir_ + ": cannot move the finished dataset into place: " + std::strerror(errno));
  committed_ = true;
}

}  // namespace vgfc::io
