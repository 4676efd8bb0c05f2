#include "io/calib_file.hpp"

#include <cmath>
#include <cstdio>

#include "io/dataset.hpp"
#include "io/file.hpp"
#include "io/json.hpp"

namespace vgfc::io {

namespace {

using calib::RigMode;

Json vec3(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }
Vec3 readVec3(const Json& v, const JsonWhere& w) { return readVector(v, 3, w); }

const char* handEyeKey(RigMode m) { return m == RigMode::kEyeInHand ? "T_c1_g" : "T_c1_b"; }
const char* targetKey(RigMode m) { return m == RigMode::kEyeInHand ? "T_b_t" : "T_t_g"; }

Json distortionJson(const Camera& c, calib::DistortionModel m) {
  using calib::DistortionModel;
  if (m == DistortionModel::kNone || m == DistortionModel::kK1K2) return Json::array({c.k1, c.k2});
  return Json::array({c.k1, c.k2, c.p1, c.p2, c.k3});
}

void readDistortion(const Json& v, const JsonWhere& w, Camera* c) {
  if (!v.is_array() || (v.size() != 2 && v.size() != 4 && v.size() != 5))
    w.fail("expected [k1, k2], [k1, k2, p1, p2] or [k1, k2, p1, p2, k3] (OpenCV's order), got " + describe(v));
  const Eigen::VectorXd d = readVector(v, static_cast<int>(v.size()), w);
  for (int i = 0; i < d.size(); ++i) JsonObject::checkRange(d(i), w[static_cast<std::size_t>(i)], -1e3, 1e3);
  c->k1 = d(0);
  c->k2 = d(1);
  if (d.size() >= 4) c->p1 = d(2), c->p2 = d(3);
  if (d.size() == 5) c->k3 = d(4);
}

Json poseSigma(const calib::PoseSigma& s) { return {{"rotation_rad", vec3(s.rotation_rad)}, {"translation_m", vec3(s.translation_m)}}; }

void readPoseSigma(const Json& s, const std::string& key, const JsonWhere& ws, calib::PoseSigma* out) {
  if (!hasMember(s, key)) return;
  const JsonWhere wp = ws / key;
  const JsonObject po(s[key], wp, {"rotation_rad", "translation_m"});
  out->rotation_rad = readVec3(member(po.json(), "rotation_rad", wp), wp / "rotation_rad");
  out->translation_m = readVec3(member(po.json(), "translation_m", wp), wp / "translation_m");
}

std::string format(const char* fmt, double a, double b = 0.0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

// The radial distortion x_d = x_n f(r), f = 1 + k1 r^2 + k2 r^4 + k3 r^6, over the undistorted
// radii that reach the image's corners (and a quarter beyond): f and the slope of the radial
// map r -> r f(r) stay within 0.2 and 5 of the pinhole's (1), so the map is monotonic with
// margin there and the Newton undistortion of camera/pinhole.cpp finds the one preimage (the
// tangential terms p1, p2 are small beside it). A map that rises faster than the pinhole's
// (k2 > 0 on a wide lens, the KUKA dataset's: slope 1.8 a quarter beyond its corners) is as
// invertible as one that rises slower; 5 times faster is no lens. "" or why not.
std::string distortionProblem(const Camera& cam, int width, int height) {
  if (!cam.distorted()) return "";
  const Mat3 kinv = cam.K.inverse();
  double rd_max = 0.0;
  for (const Vec2& c : {Vec2(0, 0), Vec2(width, 0), Vec2(0, height), Vec2(width, height)})
    rd_max = std::max(rd_max, (kinv * Vec3(c.x(), c.y(), 1.0)).head<2>().norm());
  auto f = [&](double r) { return 1.0 + r * r * (cam.k1 + r * r * (cam.k2 + r * r * cam.k3)); };
  auto df = [&](double r) { return r * (2.0 * cam.k1 + r * r * (4.0 * cam.k2 + 6.0 * cam.k3 * r * r)); };
  // Undistorted radii from 0 outwards until r f(r) has passed the corners' distorted radius.
  const int steps = 2000;
  const double r_step = 4.0 * rd_max / steps;
  double r_reach = -1.0;
  for (int i = 1; i <= steps; ++i) {
    const double r = i * r_step;
    if (f(r) < 0.2 || f(r) + r * df(r) < 0.2)
      return format("the distortion (k1 %g, k2 %g) folds the image over before its corners: the lens model is not "
                    "invertible there",
                    cam.k1, cam.k2);
    if (f(r) > 5.0 || f(r) + r * df(r) > 5.0)
      return format("the distortion (k1 %g, k2 %g) stretches the image more than 5 times before its corners: no lens "
                    "does that",
                    cam.k1, cam.k2);
    if (r_reach < 0.0 && r * f(r) >= rd_max) r_reach = r;
    if (r_reach > 0.0 && r >= 1.25 * std::max(r_reach, rd_max)) return "";
  }
  return format("the distortion (k1 %g, k2 %g) does not reach the image's corners: the lens model is not invertible "
                "there",
                cam.k1, cam.k2);
}

}  // namespace

CalibrationFile calibrationFile(const calib::SystemObservations& obs, const calib::SystemCalibration& cal,
                                const calib::CameraModel& model, const std::vector<int>& view_numbers) {
  CalibrationFile f;
  f.mode = obs.mode;
  f.cameras = obs.cameras;
  for (int k = 0; k < obs.cameras; ++k) f.rig.cam[k] = cal.params.cam[k];
  f.rig.T_c1_b = cal.params.T_c1_b;
  f.rig.T_c1_c2 = cal.params.T_c1_c2;
  f.rig.width = obs.width;
  f.rig.height = obs.height;
  f.distortion_model = model.distortion;
  f.T_t_g = cal.params.T_t_g;
  f.T_c1_g = cal.params.T_c1_g;
  f.T_b_t = cal.params.T_b_t;
  f.target_scale = cal.params.target_scale;
  f.target_scale_fitted = cal.sigma.target_scale > 0.0;
  f.rms_px = cal.rms_px;
  f.holdout_rms_px = cal.holdout_rms_px;
  f.poses_used = view_numbers;
  f.view_rms_px = cal.view_rms_px;
  f.sigma = cal.sigma;
  f.robot_error = cal.robot_error;
  f.folds = cal.folds;
  f.candidates = cal.candidates;
  f.pose_error_covariance = cal.pose_error_covariance;
  f.robot = cal.params.robot;
  return f;
}

std::string calibrationProblem(const CalibrationFile& c) {
  const StereoRig& r = c.rig;
  if (r.width < 16 || r.height < 16)
    return "image_size: expected at least 16 x 16 pixels, got " + std::to_string(r.width) + " x " + std::to_string(r.height);
  for (int k = 0; k < c.cameras; ++k) {
    const std::string key = k == 0 ? "K1" : "K2";
    const Mat3& K = r.cam[k].K;
    if (!K.allFinite() || !(K(0, 0) >= 1.0 && K(0, 0) <= 1e6 && K(1, 1) >= 1.0 && K(1, 1) <= 1e6))
      return key + format(": expected focal lengths alpha, beta of 1 to 1e6 px, got %g and %g", K(0, 0), K(1, 1));
    if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1)
      return key + ": expected an intrinsic matrix [alpha gamma u0; 0 beta v0; 0 0 1]";
    if (!(std::abs(K(0, 1)) < K(0, 0))) return key + format(": the skew gamma %g is not below the focal length %g", K(0, 1), K(0, 0));
    if (!(K(0, 2) >= 0 && K(0, 2) <= r.width && K(1, 2) >= 0 && K(1, 2) <= r.height))
      return key + format(": the principal point (%g, %g) is outside the image", K(0, 2), K(1, 2)) + " (image_size " +
             std::to_string(r.width) + " x " + std::to_string(r.height) + ")";
    const std::string d = distortionProblem(r.cam[k], r.width, r.height);
    if (!d.empty()) return (k == 0 ? "dist1: " : "dist2: ") + d;
  }
  struct Checked {
    const char* key;
    const Pose* pose;
    double min_m, max_m;
  };
  Checked poses[3];
  int n = 0;
  if (c.cameras == 2) poses[n++] = {"T_c1_c2", &r.T_c1_c2, 1e-3, 100.0};
  if (c.mode == RigMode::kEyeToHand) {
    poses[n++] = {"T_c1_b", &r.T_c1_b, 0.0, 100.0};
    poses[n++] = {"T_t_g", &c.T_t_g, 0.0, 100.0};
  } else if (c.mode == RigMode::kEyeInHand) {
    poses[n++] = {"T_c1_g", &c.T_c1_g, 0.0, 100.0};
    poses[n++] = {"T_b_t", &c.T_b_t, 0.0, 100.0};
  }
  for (int i = 0; i < n; ++i) {
    const Checked& p = poses[i];
    if (!p.pose->matrix().allFinite()) return std::string(p.key) + ": not finite";
    // The largest coordinate first: the norm of a 1e300 translation would overflow.
    const double t_max = p.pose->translation().cwiseAbs().maxCoeff();
    if (t_max > p.max_m) return std::string(p.key) + format(": a translation of %g m (expected at most %g m)", t_max, p.max_m);
    const double t = p.pose->translation().norm();
    if (t < p.min_m)
      return std::string(p.key) + format(": the cameras are %g m apart (a stereo rig needs a baseline of at least %g m)", t, p.min_m);
  }
  return "";
}

std::string encodeCalibration(const CalibrationFile& c) {
  const bool robot = calib::hasRobot(c.mode);
  Json j = Json::object();
  j["mode"] = toString(c.mode);
  for (int k = 0; k < c.cameras; ++k) {
    j[k == 0 ? "K1" : "K2"] = matrixToJson(c.rig.cam[k].K);
    j[k == 0 ? "dist1" : "dist2"] = distortionJson(c.rig.cam[k], c.distortion_model);
  }
  j["distortion_model"] = toString(c.distortion_model);
  if (c.cameras == 2) j["T_c1_c2"] = poseToJson(c.rig.T_c1_c2);
  if (c.mode == RigMode::kEyeToHand) {
    j["T_c1_b"] = poseToJson(c.rig.T_c1_b);
    j["T_t_g"] = poseToJson(c.T_t_g);
  } else if (c.mode == RigMode::kEyeInHand) {
    j["T_c1_g"] = poseToJson(c.T_c1_g);
    j["T_b_t"] = poseToJson(c.T_b_t);
  }
  j["image_size"] = {c.rig.width, c.rig.height};
  j["rms_px"] = c.rms_px;
  if (robot && c.holdout_rms_px >= 0) j["holdout_rms_px"] = c.holdout_rms_px;
  j["poses_used"] = c.poses_used;
  Json vr = Json::object();
  for (int k = 0; k < c.cameras; ++k)
    if (!c.view_rms_px[k].empty()) vr[k == 0 ? "cam1" : "cam2"] = c.view_rms_px[k];
  j["view_rms_px"] = vr;
  if (robot && c.target_scale_fitted) j["target_scale"] = c.target_scale;
  if (robot) {
    Json re = Json::object();
    re["model"] = toString(c.robot_error);
    re["folds"] = c.folds;
    Json cands = Json::array();
    for (const calib::CandidateScore& s : c.candidates)
      cands.push_back({{"model", toString(s.model)}, {"prior_deg", s.prior_rad * 180.0 / M_PI}, {"holdout_rms_px", s.holdout_rms_px},
                       {"chosen", s.chosen}});
    re["candidates"] = cands;
    const Vec6 sd = c.pose_error_covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    re["pose_error_sigma"] = {{"rotation_rad", vec3(sd.head<3>())}, {"translation_m", vec3(sd.tail<3>())}};
    if (c.robot.first_order) {
      re["mean_pose"] = poseToJson(c.robot.mean);
      re["position_scale_m"] = c.robot.position_scale_m;
      re["rotation_scale_rad"] = c.robot.rotation_scale_rad;
      re["gains"] = matrixToJson(c.robot.gains);
    }
    j["robot_error"] = re;
  }
  Json sigma = Json::object();
  for (int k = 0; k < c.cameras; ++k) {
    Json s = Json::object();
    for (int q = 0; q < calib::kCameraEntries; ++q) s[calib::kCameraEntryNames[q]] = c.sigma.cam[k](q);
    sigma[k == 0 ? "K1" : "K2"] = s;
  }
  if (c.cameras == 2) sigma["T_c1_c2"] = poseSigma(c.sigma.T_c1_c2);
  if (robot) {
    sigma[handEyeKey(c.mode)] = poseSigma(c.sigma.hand_eye);
    sigma[targetKey(c.mode)] = poseSigma(c.sigma.target);
    if (c.target_scale_fitted) sigma["target_scale"] = c.sigma.target_scale;
  }
  j["sigma"] = sigma;
  return j.dump(2) + "\n";
}

CalibrationFile parseCalibration(const std::string& text, const std::string& name) {
  const Json j = parseJson(text, name);
  const JsonWhere w{name, ""};
  const JsonObject o(j, w, {"mode", "K1", "K2", "dist1", "dist2", "distortion_model", "T_c1_c2", "T_c1_b", "T_t_g", "T_c1_g", "T_b_t",
                "image_size", "rms_px", "holdout_rms_px", "poses_used", "view_rms_px", "target_scale", "robot_error", "sigma"});
  CalibrationFile c;
  if (hasMember(j, "mode")) {
    const Json& m = j["mode"];
    if (!m.is_string() || !fromString(m.get<std::string>().c_str(), &c.mode))
      (w / "mode").fail("expected \"camera\", \"stereo\", \"eye_to_hand\" or \"eye_in_hand\"");
  }
  c.cameras = c.mode == RigMode::kCamera ? 1 : c.mode == RigMode::kStereo ? 2 : hasMember(j, "K2") ? 2 : 1;
  if (hasMember(j, "distortion_model")) {
    const Json& m = j["distortion_model"];
    if (!m.is_string() || !fromString(m.get<std::string>().c_str(), &c.distortion_model))
      (w / "distortion_model").fail("expected \"none\", \"k1k2\", \"k1k2k3\" or \"plumb_bob\"");
  }
  for (int k = 0; k < c.cameras; ++k) {
    const std::string key = k == 0 ? "K1" : "K2";
    const Mat3 K = readMat3(member(j, key, w), w / key);
    if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1 || !(K(0, 0) > 0) || !(K(1, 1) > 0))
      (w / key).fail("expected an intrinsic matrix [alpha gamma u0; 0 beta v0; 0 0 1] with alpha, beta > 0");
    c.rig.cam[k].K = K;
    const std::string dk = k == 0 ? "dist1" : "dist2";
    if (hasMember(j, dk)) readDistortion(j[dk], w / dk, &c.rig.cam[k]);
  }
  if (c.cameras == 2) c.rig.T_c1_c2 = readPose(member(j, "T_c1_c2", w), w / "T_c1_c2");
  if (c.mode == RigMode::kEyeToHand) {
    c.rig.T_c1_b = readPose(member(j, "T_c1_b", w), w / "T_c1_b");
    c.T_t_g = readPose(member(j, "T_t_g", w), w / "T_t_g");
  } else if (c.mode == RigMode::kEyeInHand) {
    c.T_c1_g = readPose(member(j, "T_c1_g", w), w / "T_c1_g");
    c.T_b_t = readPose(member(j, "T_b_t", w), w / "T_b_t");
  }
  c.rms_px = readNumber(member(j, "rms_px", w), w / "rms_px", 0.0, 1e6);
  o.num("holdout_rms_px", &c.holdout_rms_px, 0.0, 1e6);
  const Json& used = member(j, "poses_used", w);
  if (!used.is_array()) (w / "poses_used").fail("expected an array of view numbers, got " + describe(used));
  for (std::size_t i = 0; i < used.size(); ++i)
    c.poses_used.push_back(static_cast<int>(readInteger(used[i], (w / "poses_used")[i], 0, kMaxPoseIndex)));
  if (o.has("image_size")) {
    std::array<int, 2> size{};
    o.integers("image_size", &size, 1, 65535);
    c.rig.width = size[0];
    c.rig.height = size[1];
  }
  if (hasMember(j, "view_rms_px")) {
    const JsonWhere wv = w / "view_rms_px";
    const JsonObject vo(j["view_rms_px"], wv, {"cam1", "cam2"});
    for (int k = 0; k < 2; ++k) {
      const char* key = k == 0 ? "cam1" : "cam2";
      if (!hasMember(j["view_rms_px"], key)) continue;
      const Json& a = j["view_rms_px"][key];
      if (!a.is_array()) (wv / key).fail("expected an array of pixels, got " + describe(a));
      for (std::size_t i = 0; i < a.size(); ++i) c.view_rms_px[k].push_back(readNumber(a[i], (wv / key)[i]));
    }
  }
  if (hasMember(j, "target_scale")) {
    c.target_scale = readNumber(j["target_scale"], w / "target_scale");
    c.target_scale_fitted = true;
  }
  if (hasMember(j, "robot_error")) {
    const Json& re = j["robot_error"];
    const JsonWhere wr = w / "robot_error";
    const JsonObject ro(re, wr, {"model", "folds", "candidates", "pose_error_sigma", "mean_pose", "position_scale_m", "rotation_scale_rad", "gains"});
    if (hasMember(re, "model") && !(re["model"].is_string() && fromString(re["model"].get<std::string>().c_str(), &c.robot_error)))
      (wr / "model").fail("expected closed_form, images, exact or first_order");
    if (hasMember(re, "folds")) c.folds = readInt(re["folds"], wr / "folds");
    if (hasMember(re, "gains")) {
      c.robot.first_order = true;
      c.robot.gains = readMatrix(re["gains"], 6, 6, wr / "gains");
      c.robot.mean = readPose(member(re, "mean_pose", wr), wr / "mean_pose");
      c.robot.position_scale_m = readNumber(member(re, "position_scale_m", wr), wr / "position_scale_m");
      c.robot.rotation_scale_rad = readNumber(member(re, "rotation_scale_rad", wr), wr / "rotation_scale_rad");
    }
  }
  if (hasMember(j, "sigma")) {
    const Json& s = j["sigma"];
    const JsonWhere ws = w / "sigma";
    const JsonObject so(s, ws, {"K1", "K2", "T_c1_b", "T_c1_c2", "T_t_g", "T_c1_g", "T_b_t", "target_scale"});
    for (int k = 0; k < 2; ++k) {
      const std::string key = k == 0 ? "K1" : "K2";
      if (!hasMember(s, key)) continue;
      const JsonObject ko(s[key], ws / key, calib::kCameraEntryNames, calib::kCameraEntries);
      for (int q = 0; q < calib::kCameraEntries; ++q) ko.num(calib::kCameraEntryNames[q], &c.sigma.cam[k](q), 0.0, 1e9);
    }
    readPoseSigma(s, "T_c1_c2", ws, &c.sigma.T_c1_c2);
    readPoseSigma(s, handEyeKey(c.mode), ws, &c.sigma.hand_eye);
    readPoseSigma(s, targetKey(c.mode), ws, &c.sigma.target);
    if (hasMember(s, "target_scale")) c.sigma.target_scale = readNumber(s["target_scale"], ws / "target_scale");
  }
  const std::string problem = calibrationProblem(c);
  if (!problem.empty()) throw IoError(name + ": " + problem);
  return c;
}

void writeCalibration(const std::string& path, const CalibrationFile& c) { writeFileAtomic(path, encodeCalibration(c)); }

CalibrationFile readCalibration(const std::string& path) {
  return parseCalibration(readFile(path, JsonLimits{}.max_bytes), path);
}

}  // namespace vgfc::io
