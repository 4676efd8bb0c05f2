#include "mission/draw/online_calib.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <nlohmann/json.hpp>

#include "base/units.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::mission::draw {

namespace {

constexpr int kSearchPx = 3;        // the offset grid's half width, frame to frame
constexpr int kWideSearchPx = 14;   // ... after a frame without the dots (a camera bump: 7-10 px)
constexpr int kRoughSearchPx = 40;  // ... from a rough start (2 deg, 2 cm)
constexpr double kConsistentPx = 1.5;
constexpr double kImageMarginPx = 8.0;
constexpr double kMaxSpeed_m_s = 0.1;
constexpr int kUseAfter = 4;
constexpr double kMaxRate_rad_s = 0.5;

// A calibrated start: the batch calibration's few millimetres and hundredths of a degree
// (docs/calibration.md); a rough one: the 2 cm / 2 deg of --calib-rough.
calib::OnlineSettings settingsFor(bool rough) {
  calib::OnlineSettings s;
  s.prior_sigma_m = rough ? 0.02 : 0.005;
  s.prior_sigma_rad = (rough ? 2.0 : 0.2) * kRadPerDeg;
  return s;
}

}  // namespace

StereoRig roughRig(const StereoRig& rig, std::uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x6361'6c69'6272'6f75ULL);
  std::normal_distribution<double> n;
  auto unit = [&] {
    const Vec3 v(n(rng), n(rng), n(rng));
    return Vec3(v.normalized());
  };
  Pose t_c_b[2];
  for (int k = 0; k < 2; ++k) {
    Vec6 d;
    d.head<3>() = 0.02 * unit();
    d.tail<3>() = 2.0 * kRadPerDeg * unit();
    t_c_b[k] = calib::perturbLeft(rig.T_c_b(k), d);
  }
  StereoRig r = rig;
  r.T_c1_b = t_c_b[0];
  r.T_c1_c2 = t_c_b[0] * t_c_b[1].inverse();
  return r;
}

void OnlineCalib::configure(const StereoRig& rig, const std::array<Vec3, 4>& dots_g, const BlobParams& blob, bool rough) {
  start_rig_ = rig;
  dots_g_ = dots_g;
  blob_ = blob;
  rough_ = rough;
  est_.configure(rig, dots_g, 4, settingsFor(rough));
  start();
}

void OnlineCalib::start() {
  est_.reset();
  in_use_ = rough_;
  used_ = false;
  reconverging_ = false;
  history_head_ = history_count_ = 0;
  offset_px_[0] = offset_px_[1] = Vec2::Zero();
  radius_px_[0] = radius_px_[1] = rough_ ? kRoughSearchPx : kWideSearchPx;
  frames_used_ = {};
  frames_missed_ = {};
  first_alarm_s_ = -1.0;
  first_alarm_camera_ = 0;
}

void OnlineCalib::sense(double t_s, const Pose& t_b_g) {
  history_[static_cast<std::size_t>(history_head_)] = Sample{t_s, t_b_g};
  history_head_ = (history_head_ + 1) % kHistory;
  history_count_ = std::min(history_count_ + 1, kHistory);
}

bool OnlineCalib::poseAt(double t_s, Pose* t_b_g) const {
  // The two measured poses around t_s: translation linear, rotation by slerp between them.
  for (int n = 1; n < history_count_; ++n) {
    const auto& a = history_[static_cast<std::size_t>((history_head_ - n - 1 + 2 * kHistory) % kHistory)];
    const auto& b = history_[static_cast<std::size_t>((history_head_ - n + 2 * kHistory) % kHistory)];
    if (a.t_s > t_s || b.t_s < t_s) continue;
    const double f = b.t_s > a.t_s ? (t_s - a.t_s) / (b.t_s - a.t_s) : 0.0;
    const Eigen::Quaterniond qa(a.t_b_g.rotation()), qb(b.t_b_g.rotation());
    *t_b_g = makePose(qa.slerp(f, qb).toRotationMatrix(), (1.0 - f) * a.t_b_g.translation() + f * b.t_b_g.translation());
    return true;
  }
  return false;
}

bool OnlineCalib::slow(double t_s) const {
  // The drives report their joints a cycle late and a frame is not one instant: fast moves
  // (the park and home moves) are left out; the servo's 8 cm/s and the drawing's 4 cm/s stay.
  Pose a, b;
  constexpr double kDt = 0.02;
  if (!poseAt(t_s - kDt, &a) || !poseAt(t_s, &b)) return false;
  const PoseDistance d = poseDistance(a, b);
  return d.translation_m / kDt < kMaxSpeed_m_s && d.rotation_rad / kDt < kMaxRate_rad_s;
}

bool OnlineCalib::measure(int k, const GrayView& image, const Pose& t_b_g, calib::OnlineObservation* o) {
  const auto c = static_cast<std::size_t>(k);
  const Pose t_c_b = est_.camera(k).pose();
  const Camera& cam = start_rig_.cam[k];
  std::array<Vec2, 4> pred{};
  for (std::size_t i = 0; i < 4; ++i) {
    const Vec3 x_c = t_c_b * (t_b_g * dots_g_[i]);
    if (!inFront(x_c)) return false;
    pred[i] = project(cam, x_c);
    if (!start_rig_.inImage(pred[i] + offset_px_[c], kImageMarginPx)) return false;
  }
  // The common offset that puts the darkest 2 x 2 blocks under the four predictions.
  auto darkness = [&](const Vec2& p) {
    const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
    int v = 255;
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx)
        if (image.contains(x + dx, y + dy)) v = std::min(v, static_cast<int>(image.at(x + dx, y + dy)));
    return v;
  };
  const int r = radius_px_[c];
  int best = std::numeric_limits<int>::max();
  Vec2 best_d = offset_px_[c];
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      const Vec2 d = offset_px_[c] + Vec2(dx, dy);
      int score = 0;
      for (const Vec2& p : pred) score += darkness(p + d);
      if (score < best) {
        best = score;
        best_d = d;
      }
    }
  // Each dot's centroid there; one common offset for all four.
  Vec2 mean = Vec2::Zero();
  for (std::size_t i = 0; i < 4; ++i) {
    Blob b;
    if (extractBlob(image, pred[i] + best_d, blob_, &b) != BlobStatus::kOk) return false;
    o->uv[i] = b.centroid_px;
    o->valid[i] = true;
    mean += (b.centroid_px - pred[i]) / 4.0;
  }
  for (std::size_t i = 0; i < 4; ++i)
    if ((o->uv[i] - pred[i] - mean).norm() > kConsistentPx) return false;
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = 0; j < i; ++j)
      if ((o->uv[i] - o->uv[j]).norm() < 2.0) return false;
  offset_px_[c] = mean;
  return true;
}

bool OnlineCalib::process(const CameraFrames& frames, StereoRig* rig) {
  bool moved = false;
  for (int k = 0; k < kCameras; ++k) {
    const auto c = static_cast<std::size_t>(k);
    if (!frames.fresh(k)) continue;
    calib::OnlineObservation o;
    o.t_s = frames.stamp(k);
    if (!poseAt(o.t_s, &o.t_b_g) || !slow(o.t_s)) continue;
    if (!measure(k, frames.image(k).view(), o.t_b_g, &o)) {
      ++frames_missed_[c];
      // Until the rough start has been calibrated, its error (up to ~36 px) is searched.
      radius_px_[c] = rough_ && est_.camera(k).windowSize() < calib::kOnlineWindow ? kRoughSearchPx : kWideSearchPx;
      continue;
    }
    radius_px_[c] = kSearchPx;
    ++frames_used_[c];
    calib::OnlineCameraPose& cam = est_.camera(k);
    if (cam.add(o)) {
      moved = true;
      in_use_ = true;  // the starting calibration is known wrong now
      reconverging_ = true;
      // The estimate's prediction now carries the jump in the offset; it re-converges.
      if (first_alarm_s_ < 0.0) {
        first_alarm_s_ = o.t_s;
        first_alarm_camera_ = k + 1;
      }
    }
  }
  // Servo with the estimate once both windows hold kUseAfter observations since the start or
  // the last alarm (a third of a second of frames: the jump itself is seen in a few).
  if (in_use_ && est_.camera(0).windowSize() >= kUseAfter && est_.camera(1).windowSize() >= kUseAfter) {
    const StereoRig e = est_.rig();
    rig->T_c1_b = e.T_c1_b;
    rig->T_c1_c2 = e.T_c1_c2;
    used_ = true;
    reconverging_ = false;
    // The offsets were relative to the old estimate; the new one predicts the dots itself.
  }
  return moved;
}

bool OnlineCalib::suspect() const {
  if (reconverging_) return true;
  for (int k = 0; k < kCameras; ++k) {
    const calib::OnlineCameraPose& c = est_.camera(k);
    if (c.test().s >= c.threshold() / calib::OnlineSettings{}.persistence - 1e-9) return true;
  }
  return false;
}

void OnlineCalib::summarize(nlohmann::json* summary) const {
  nlohmann::json& j = (*summary)["calib"]["online"];
  j["updates"] = est_.updates();
  j["bump_detected_s"] = first_alarm_s_ >= 0.0 ? nlohmann::json(first_alarm_s_) : nlohmann::json(nullptr);
  j["bump_camera"] = first_alarm_camera_;
  j["in_use"] = used_;
  j["rough_start"] = rough_;
  const StereoRig e = est_.rig();
  auto matrix = [](const Pose& p) {
    nlohmann::json m = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) m.push_back({p.matrix()(r, 0), p.matrix()(r, 1), p.matrix()(r, 2), p.matrix()(r, 3)});
    return m;
  };
  j["T_c1_b"] = matrix(e.T_c1_b);
  j["T_c1_c2"] = matrix(e.T_c1_c2);
  nlohmann::json cams = nlohmann::json::array();
  for (int k = 0; k < kCameras; ++k) {
    const calib::OnlineCameraPose& c = est_.camera(k);
    const Mat6 cov = c.covariance();
    const double sig_m = std::sqrt(cov.diagonal().head<3>().maxCoeff());
    const double sig_rad = std::sqrt(cov.diagonal().tail<3>().maxCoeff());
    cams.push_back({{"frames_used", frames_used_[static_cast<std::size_t>(k)]},
                    {"frames_missed", frames_missed_[static_cast<std::size_t>(k)]},
                    {"alarms", c.alarms()},
                    {"residual_sigma_px", std::sqrt(c.test().sigma2)},
                    {"rms_px", c.rms_px()},
                    {"sigma_mm", sig_m * 1e3},
                    {"sigma_deg", sig_rad * kDegPerRad}});
  }
  j["cameras"] = cams;
}

}  // namespace vgfc::mission::draw
