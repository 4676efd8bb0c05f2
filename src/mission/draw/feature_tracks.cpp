#include "mission/draw/feature_tracks.hpp"

#include "mission/draw/records.hpp"

#include "camera/pinhole.hpp"
#include "vision/blob.hpp"

namespace vgfc::mission::draw {

void FeatureTracks::configure(const TrackerConfig& dots, const TrackerConfig& band) {
  dots_.configure(dots);
  band_.configure(band);
}

void FeatureTracks::reset() {
  for (int k = 0; k < kCameras; ++k)
    for (int i = 0; i < kMaxFeaturesPerCamera; ++i) {
      dots_.stop(k, i);
      band_.stop(k, i);
    }
}

void FeatureTracks::stop(Tracked o) {
  FeatureTracker& tr = trackerOf(o);
  for (int k = 0; k < kCameras; ++k)
    for (int i = 0; i < pointCount(o); ++i) tr.stop(k, i);
}

void FeatureTracks::process(const CameraFrames& frames) {
  for (int k = 0; k < kCameras; ++k) {
    if (!frames.fresh(k)) continue;
    dots_.processFrame(k, frames.image(k).view(), frames.stamp(k));
    band_.processFrame(k, frames.image(k).view(), frames.stamp(k));
  }
}

Vec2& FeatureTracks::bias(Tracked o, int k, int i) {
  const auto c = static_cast<std::size_t>(k);
  return o == Tracked::kGripperDots ? dots_bias_[c][static_cast<std::size_t>(i)] : band_bias_[c];
}

bool FeatureTracks::acquireByPrediction(Tracked o, const StereoRig& rig, const ToolView& tool, const Pose& t_b_g,
                                        const CameraFrames& frames, double gate_px, Note* note, AcquireView* view) {
  const int n = pointCount(o);
  FeatureTracker& tr = trackerOf(o);
  std::array<std::array<Vec2, kGripperFeatures>, kCameras> found{}, predicted{};
  if (view != nullptr) view->clear(DrawRecords::kViewGripper);
  for (int k = 0; k < kCameras; ++k) {
    const auto c = static_cast<std::size_t>(k);
    for (int i = 0; i < n; ++i) {
      const auto s = static_cast<std::size_t>(i);
      predicted[c][s] = tool.image(rig, o, i, k, t_b_g);
      if (view != nullptr) view->add(k, predicted[c][s], ViewMark::kExpected, DrawRecords::kViewGripper);
      BlobParams bp = tr.config().blob;
      bp.window_size = bp.window_size + 4;
      Blob b;
      if (extractBlob(frames.image(k).view(), predicted[c][s], bp, &b) != BlobStatus::kOk) {
        bp.window_size = tr.config().blob.window_size;
        extractBlob(frames.image(k).view(), predicted[c][s], bp, &b);
      }
      bool ok = b.status == BlobStatus::kOk && (b.centroid_px - predicted[c][s]).norm() <= gate_px;
      for (int j = 0; j < i && ok; ++j) ok = (found[c][static_cast<std::size_t>(j)] - b.centroid_px).norm() > 2.0;
      if (!ok) {
        note->set("%s %d not found where the kinematics put it in camera %d (%s)",
                  o == Tracked::kGripperDots ? "gripper dot" : "tip mark", i, k + 1, toString(b.status));
        return false;
      }
      found[c][s] = b.centroid_px;
      if (view != nullptr) view->add(k, b.centroid_px, ViewMark::kMatched, DrawRecords::kViewGripper);
    }
  }
  for (int k = 0; k < kCameras; ++k)
    for (int i = 0; i < n; ++i) {
      const auto c = static_cast<std::size_t>(k), s = static_cast<std::size_t>(i);
      tr.start(k, i, found[c][s], frames.stamp(k));
      bias(o, k, i) = found[c][s] - predicted[c][s];
    }
  return true;
}

bool FeatureTracks::ok(Tracked o) const {
  const FeatureTracker& tr = tracker(o);
  for (int k = 0; k < kCameras; ++k)
    for (int i = 0; i < pointCount(o); ++i) {
      const TrackStatus s = tr.status(k, i);
      if (s != TrackStatus::kTracking && s != TrackStatus::kHeld) return false;
    }
  return true;
}

bool FeatureTracks::reacquire(Tracked o, const StereoRig& rig, const ToolView& tool, const Pose& t_b_g,
                              const CameraFrames& frames, double gate_px) {
  FeatureTracker& tr = trackerOf(o);
  const BlobParams bp = tr.config().blob;
  for (int k = 0; k < kCameras; ++k) {
    if (!frames.fresh(k)) continue;
    for (int i = 0; i < pointCount(o); ++i) {
      if (tr.status(k, i) == TrackStatus::kTracking || tr.status(k, i) == TrackStatus::kHeld) continue;
      // Where the kinematics and the calibration put it, with the offset seen when it was
      // first found: a blob further away is something else (a board dot beside the tip).
      const Vec2 expected = tool.image(rig, o, i, k, t_b_g) + bias(o, k, i);
      Blob b;
      if (extractBlob(frames.image(k).view(), expected, bp, &b) != BlobStatus::kOk) continue;
      if ((b.centroid_px - expected).norm() > gate_px) continue;
      tr.start(k, i, b.centroid_px, frames.stamp(k));
    }
  }
  return ok(o);
}

void FeatureTracks::predict(Tracked o, double t_s, StereoFeatures* y) const {
  const FeatureTracker& tr = tracker(o);
  y->count = pointCount(o);
  for (int k = 0; k < kCameras; ++k)
    for (int i = 0; i < y->count; ++i) y->uv[k][static_cast<std::size_t>(i)] = tr.predict(k, i, t_s).position_px;
}

void FeatureTracks::feed(Tracked o, const StereoRig& rig, const ToolView& tool, const Pose& t_b_g, const Vec6& screw,
                         double t_s) {
  FeatureTracker& tr = trackerOf(o);
  const Vec3 v = screw.head<3>(), w = screw.tail<3>();
  const Vec3 p = t_b_g.translation();
  for (int i = 0; i < pointCount(o); ++i) {
    const Vec3 x_b = t_b_g * tool.point(o, i);
    const Vec3 x_dot = v + w.cross(x_b - p);  // THE SCREW (math/pose.hpp)
    for (int k = 0; k < kCameras; ++k) {
      const Pose t_c_b = rig.T_c_b(k);
      const Vec2 uv_dot = projectionJacobian(rig.cam[k], t_c_b * x_b) * (t_c_b.rotation() * x_dot);
      tr.setInput(k, i, uv_dot, t_s);
    }
  }
}

void FeatureTracks::setRobotLag(double lag_s) {
  for (FeatureTracker* tr : {&dots_, &band_}) {
    TrackerConfig c = tr->config();
    c.model.time_constant_s = lag_s;
    tr->configure(c);
  }
}

}  // namespace vgfc::mission::draw
