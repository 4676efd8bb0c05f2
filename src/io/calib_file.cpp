#include "io/calib_file.hpp"

#include "io/file.hpp"
#include "io/json.hpp"

namespace vgfc::io {

namespace {

const char* const kCamKeys[7] = {"alpha", "beta", "gamma", "u0", "v0", "k1", "k2"};
const char* const kPoseKeys[3] = {"T_c1_b", "T_c1_c2", "T_t_g"};

Json vec3(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

Vec3 readVec3(const Json& v, const JsonWhere& w) { return readVector(v, 3, w); }

}  // namespace

std::string encodeCalibration(const CalibrationFile& c) {
  Json j = Json::object();
  j["K1"] = matrixToJson(c.rig.cam[0].K);
  j["K2"] = matrixToJson(c.rig.cam[1].K);
  j["T_c1_b"] = poseToJson(c.rig.T_c1_b);
  j["T_c1_c2"] = poseToJson(c.rig.T_c1_c2);
  j["T_t_g"] = poseToJson(c.T_t_g);
  j["rms_px"] = c.rms_px;
  j["poses_used"] = c.poses_used;
  Json sigma = Json::object();
  for (int k = 0; k < 2; ++k) {
    Json s = Json::object();
    for (int q = 0; q < 7; ++q) s[kCamKeys[q]] = c.sigma.cam[k][q];
    sigma[k == 0 ? "K1" : "K2"] = s;
  }
  const Vec3* rot[3] = {&c.sigma.T_c1_b_rot_rad, &c.sigma.T_c1_c2_rot_rad, &c.sigma.T_t_g_rot_rad};
  const Vec3* tra[3] = {&c.sigma.T_c1_b_trans_m, &c.sigma.T_c1_c2_trans_m, &c.sigma.T_t_g_trans_m};
  for (int q = 0; q < 3; ++q) sigma[kPoseKeys[q]] = {{"rotation_rad", vec3(*rot[q])}, {"translation_m", vec3(*tra[q])}};
  j["sigma"] = sigma;
  j["dist1"] = {c.rig.cam[0].k1, c.rig.cam[0].k2};
  j["dist2"] = {c.rig.cam[1].k1, c.rig.cam[1].k2};
  j["image_size"] = {c.rig.width, c.rig.height};
  return j.dump(2) + "\n";
}

CalibrationFile parseCalibration(const std::string& text, const std::string& name) {
  const Json j = parseJson(text, name);
  const JsonWhere w{name, ""};
  checkKeys(j, {"K1", "K2", "T_c1_b", "T_c1_c2", "T_t_g", "rms_px", "poses_used", "sigma", "dist1", "dist2", "image_size"}, w);
  CalibrationFile c;
  for (int k = 0; k < 2; ++k) {
    const std::string key = k == 0 ? "K1" : "K2";
    const Mat3 K = readMat3(member(j, key, w), w / key);
    if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1 || !(K(0, 0) > 0) || !(K(1, 1) > 0))
      (w / key).fail("expected an intrinsic matrix [alpha gamma u0; 0 beta v0; 0 0 1] with alpha, beta > 0");
    c.rig.cam[k].K = K;
    const std::string dk = k == 0 ? "dist1" : "dist2";
    if (hasMember(j, dk)) {
      const Eigen::VectorXd d = readVector(j[dk], 2, w / dk);
      c.rig.cam[k].k1 = d(0);
      c.rig.cam[k].k2 = d(1);
    }
  }
  c.rig.T_c1_b = readPose(member(j, "T_c1_b", w), w / "T_c1_b");
  c.rig.T_c1_c2 = readPose(member(j, "T_c1_c2", w), w / "T_c1_c2");
  c.T_t_g = readPose(member(j, "T_t_g", w), w / "T_t_g");
  c.rms_px = readNumber(member(j, "rms_px", w), w / "rms_px");
  const Json& used = member(j, "poses_used", w);
  if (!used.is_array()) (w / "poses_used").fail("expected an array of pose indices");
  for (std::size_t i = 0; i < used.size(); ++i) c.poses_used.push_back(readInt(used[i], (w / "poses_used")[i]));
  if (hasMember(j, "image_size")) {
    const Eigen::VectorXd s = readVector(j["image_size"], 2, w / "image_size");
    c.rig.width = static_cast<int>(s(0));
    c.rig.height = static_cast<int>(s(1));
    if (c.rig.width <= 0 || c.rig.height <= 0 || c.rig.width != s(0) || c.rig.height != s(1))
      (w / "image_size").fail("expected [width, height] in whole pixels");
  }
  if (hasMember(j, "sigma")) {
    const Json& s = j["sigma"];
    const JsonWhere ws = w / "sigma";
    checkKeys(s, {"K1", "K2", "T_c1_b", "T_c1_c2", "T_t_g"}, ws);
    for (int k = 0; k < 2; ++k) {
      const std::string key = k == 0 ? "K1" : "K2";
      if (!hasMember(s, key)) continue;
      for (int q = 0; q < 7; ++q)
        if (hasMember(s[key], kCamKeys[q])) c.sigma.cam[k][q] = readNumber(s[key][kCamKeys[q]], ws / key / kCamKeys[q]);
    }
    Vec3* rot[3] = {&c.sigma.T_c1_b_rot_rad, &c.sigma.T_c1_c2_rot_rad, &c.sigma.T_t_g_rot_rad};
    Vec3* tra[3] = {&c.sigma.T_c1_b_trans_m, &c.sigma.T_c1_c2_trans_m, &c.sigma.T_t_g_trans_m};
    for (int q = 0; q < 3; ++q) {
      if (!hasMember(s, kPoseKeys[q])) continue;
      const JsonWhere wp = ws / kPoseKeys[q];
      *rot[q] = readVec3(member(s[kPoseKeys[q]], "rotation_rad", wp), wp / "rotation_rad");
      *tra[q] = readVec3(member(s[kPoseKeys[q]], "translation_m", wp), wp / "translation_m");
    }
  }
  return c;
}

void writeCalibration(const std::string& path, const CalibrationFile& c) { writeFileAtomic(path, encodeCalibration(c)); }

CalibrationFile readCalibration(const std::string& path) { return parseCalibration(readFile(path), path); }

}  // namespace vgfc::io
