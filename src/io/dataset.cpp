#include "io/dataset.hpp"

#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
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
  const JsonObject o(j, w, {"inner_corners", "square_m", "mount"});
  const Json& ic = member(j, "inner_corners", w);
  if (!ic.is_array() || ic.size() != 2) (w / "inner_corners").fail("expected [cols, rows], got " + describe(ic));
  std::array<int, 2> cr{};
  o.integers("inner_corners", &cr, 2, 100);
  calib::ChessboardTarget t;
  t.cols = cr[0];
  t.rows = cr[1];
  t.square_m = readNumber(member(j, "square_m", w), w / "square_m");
  if (!(t.square_m > 0.0 && t.square_m < 1.0)) (w / "square_m").fail("expected a square size in metres in (0, 1)");
  if (hasMember(j, "mount")) {
    const Json& m = j["mount"];
    if (!m.is_string() || !fromString(m.get<std::string>().c_str(), &t.mount))
      (w / "mount").fail("expected \"gripper\" (the target on the gripper, cameras fixed) or \"world\" (the target fixed, "
                         "cameras on the gripper)");
  }
  return t;
}

std::string encodeTargetJson(const calib::ChessboardTarget& t) {
  Json j;
  j["inner_corners"] = {t.cols, t.rows};
  j["square_m"] = t.square_m;
  if (t.mount != calib::TargetMount::kGripper) j["mount"] = toString(t.mount);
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
    p.T_b_g = makePose(projectToRotation(r), Vec3(v[10], v[11], v[12]));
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

namespace {

bool isDirectory(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// The images of one camera folder by number: "cam1/7.png" -> 7.
// Listed with opendir/readdir: libstdc++'s directory_iterator ends the program (std::terminate)
// when an allocation fails inside its increment, so out of memory could not be reported.
std::map<int, std::string> cameraImages(const std::string& dir, int camera) {
  const std::string folder = "cam" + std::to_string(camera + 1);
  const std::string path = dir + "/" + folder;
  std::unique_ptr<DIR, int (*)(DIR*)> listing(::opendir(path.c_str()), &::closedir);
  if (!listing) throw IoError(path + ": cannot list the folder: " + std::strerror(errno));
  std::map<int, std::string> out;
  while (const dirent* e = ::readdir(listing.get())) {
    const std::string name = e->d_name;
    const std::string rel = folder + "/" + name;
    struct stat st;
    if (::stat((dir + "/" + rel).c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
    const std::size_t dot = name.find_last_of('.');
    if (dot == std::string::npos || dot == 0) continue;
    std::string ext = name.substr(dot);
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext != ".pgm" && ext != ".png" && ext != ".jpg" && ext != ".jpeg") continue;
    const std::string stem = name.substr(0, dot);
    if (stem.empty() || stem.size() > 5 || stem.find_first_not_of("0123456789") != std::string::npos)
      throw IoError(dir + "/" + rel + ": expected an image named by its view's number (NNN.pgm, NNN.png, NNN.jpg)");
    const int n = std::stoi(stem);
    const auto [it, fresh] = out.emplace(n, rel);
    if (!fresh) throw IoError(dir + "/" + rel + ": view " + std::to_string(n) + " has another image, " + it->second);
  }
  return out;
}

}  // namespace

Dataset readDataset(const std::string& dir) {
  if (!isDirectory(dir))
    throw IoError(dir + ": not a dataset directory (expected target.json, cam1/ and optionally cam2/, poses.csv)");
  Dataset d;
  d.dir = dir;
  const std::string tj = dir + "/target.json", pc = dir + "/poses.csv";
  d.target = parseTargetJson(readFile(tj, 64 << 10), tj);
  if (!isDirectory(dir + "/cam1")) throw IoError(dir + "/cam1: missing (the images of camera 1)");
  std::array<std::map<int, std::string>, 2> images{cameraImages(dir, 0), {}};
  d.cameras = isDirectory(dir + "/cam2") ? 2 : 1;
  if (d.cameras == 2) images[1] = cameraImages(dir, 1);
  struct stat st;
  const bool robot = ::stat(pc.c_str(), &st) == 0;
  if (robot) {
    d.mode = d.target.mount == calib::TargetMount::kWorld ? calib::RigMode::kEyeInHand : calib::RigMode::kEyeToHand;
    d.poses = parsePosesCsv(readFile(pc, kMaxPosesBytes), pc);
    if (d.poses.empty()) throw IoError(pc + ": no poses");
    for (const DatasetPose& p : d.poses) {
      DatasetView v;
      v.index = p.index;
      v.T_b_g = p.T_b_g;
      for (int k = 0; k < d.cameras; ++k) {
        const auto it = images[k].find(p.index);
        if (it == images[k].end())
          throw IoError(dir + "/" + datasetImageName(k, p.index) + ": cannot open (no image numbered " + std::to_string(p.index) +
                        " in cam" + std::to_string(k + 1) + "/ for the pose of poses.csv)");
        v.image[k] = it->second;
      }
      d.views.push_back(v);
    }
    return d;
  }
  d.mode = d.cameras == 2 ? calib::RigMode::kStereo : calib::RigMode::kCamera;
  std::map<int, DatasetView> byNumber;
  for (int k = 0; k < d.cameras; ++k)
    for (const auto& [n, rel] : images[k]) {
      byNumber[n].index = n;
      byNumber[n].image[k] = rel;
    }
  for (const auto& [n, v] : byNumber) d.views.push_back(v);
  if (d.views.empty()) throw IoError(dir + "/cam1: no images (NNN.pgm, NNN.png, NNN.jpg)");
  return d;
}

void checkCalibrationImageSize(const PgmImage& img, const std::string& path) {
  if (img.width < kMinImageSide || img.height < kMinImageSide)
    throw IoError(path + ": a " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                  " image is too small for a calibration image (at least " + std::to_string(kMinImageSide) +
                  " pixels on a side)");
}

PgmImage readDatasetImage(const Dataset& d, int camera, int index) {
  for (const DatasetView& v : d.views)
    if (v.index == index) {
      if (v.image[camera].empty())
        throw IoError(d.dir + "/cam" + std::to_string(camera + 1) + ": no image numbered " + std::to_string(index));
      const std::string path = d.dir + "/" + v.image[camera];
      PgmImage img = readPgm(path);
      checkCalibrationImageSize(img, path);
      return img;
    }
  throw IoError(d.dir + ": no view numbered " + std::to_string(index));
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
