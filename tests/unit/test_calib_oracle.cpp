// src/calib against independent computations on the thesis rig (section 3.1): OpenCV's
// calibrateCamera and its
// calibrateCamera + calibrateRobotWorldHandEye pipeline on the same corners, and the
// improvement of the hand-target pose by the final step (Figure 3.5).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "base/units.hpp"
#include "calib/least_squares.hpp"
#include "calib/system.hpp"
#include "calib/thesis_rig.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {
namespace {

SystemObservations thesisData(double sigma_px, unsigned seed) {
  std::mt19937 rng(seed);
  return virtualObservations(thesisRig(), thesisStudyPoses(), thesisTarget(), sigma_px, rng);
}

double rotErrDeg(const Pose& a, const Pose& b) { return rotationAngle(a.linear().transpose() * b.linear()) * kDegPerRad; }
double transErrM(const Pose& a, const Pose& b) { return (a.translation() - b.translation()).norm(); }
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace
}  // namespace vgfc::calib

namespace vgfc::calib {
namespace {

struct CvCamera {
  Mat3 K;
  std::vector<Pose> T_c_t;
};

Pose poseFromCv(const cv::Mat& rvec_or_r, const cv::Mat& t) {
  cv::Mat r = rvec_or_r;
  if (r.rows * r.cols == 3) cv::Rodrigues(rvec_or_r, r);
  Mat3 rr;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) rr(a, b) = r.at<double>(a, b);
  return makePose(rr, Vec3(t.at<double>(0), t.at<double>(1), t.at<double>(2)));
}

// cv::calibrateCamera with skew (always) and distortion fixed to zero.
CvCamera cvCalibrate(const std::vector<Vec3>& model, const std::vector<ViewCorners>& views) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const ViewCorners& v : views) {
    obj.emplace_back();
    img.emplace_back();
    for (std::size_t j = 0; j < model.size(); ++j) {
      obj.back().emplace_back(model[j].x(), model[j].y(), model[j].z());
      img.back().emplace_back(v[j].x(), v[j].y());
    }
  }
  cv::Mat k, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  const int flags = cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3;
  cv::calibrateCamera(obj, img, cv::Size(kThesisImageWidth, kThesisImageHeight), k, dist, rvecs, tvecs, flags,
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-15));
  CvCamera out;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) out.K(a, b) = k.at<double>(a, b);
  for (std::size_t i = 0; i < views.size(); ++i) out.T_c_t.push_back(poseFromCv(rvecs[i], tvecs[i]));
  return out;
}

// cv::calibrateRobotWorldHandEye in the eye-to-hand relabelling: world2cam <- T_c_t,
// base2gripper <- T_b_g; then base2world is T_t_g and gripper2cam is T_c_b.
std::pair<Pose, Pose> cvHandEye(const std::vector<Pose>& T_c_t, const std::vector<Pose>& T_b_g) {
  std::vector<cv::Mat> r_a, t_a, r_b, t_b;
  auto push = [](const Pose& p, std::vector<cv::Mat>* r, std::vector<cv::Mat>* t) {
    cv::Mat rm(3, 3, CV_64F), tm(3, 1, CV_64F);
    for (int a = 0; a < 3; ++a) {
      tm.at<double>(a) = p.translation()(a);
      for (int b = 0; b < 3; ++b) rm.at<double>(a, b) = p.linear()(a, b);
    }
    r->push_back(rm);
    t->push_back(tm);
  };
  for (std::size_t i = 0; i < T_c_t.size(); ++i) {
    push(T_c_t[i], &r_a, &t_a);
    push(T_b_g[i], &r_b, &t_b);
  }
  cv::Mat r_x, t_x, r_z, t_z;
  cv::calibrateRobotWorldHandEye(r_a, t_a, r_b, t_b, r_x, t_x, r_z, t_z, cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH);
  return {poseFromCv(r_x, t_x), poseFromCv(r_z, t_z)};
}

TEST(CalibOracle, OpenCvRobotWorldHandEyeRelabellingIsExactOnNoiseFreePoses) {
  const SystemParameters rig = thesisRig();
  std::vector<Pose> cam;
  for (const Pose& p : thesisStudyPoses()) cam.push_back(rig.T_c1_b * p * rig.T_t_g.inverse());
  const auto [x, z] = cvHandEye(cam, thesisStudyPoses());
  EXPECT_LT(transErrM(x, rig.T_t_g), 1e-6);
  EXPECT_LT(transErrM(z, rig.T_c1_b), 1e-6);
  EXPECT_LT(rotErrDeg(z, rig.T_c1_b), 1e-5);
}

// Step 1 + ML refinement against cv::calibrateCamera on the same corners, on a zero-skew rig
// (OpenCV has no skew): focal lengths within 0.1%, principal points within 0.5 px.
TEST(CalibOracle, Step1MatchesOpenCvCalibrateCamera) {
  SystemParameters rig = thesisRig();
  rig.cam[0].K(0, 1) = rig.cam[1].K(0, 1) = 0.0;
  for (unsigned seed = 0; seed < 5; ++seed) {
    std::mt19937 rng(50 + seed);
    const SystemObservations obs = virtualObservations(rig, thesisStudyPoses(), thesisTarget(), 0.1, rng);
    for (int k = 0; k < 2; ++k) {
      RefineOptions zero_skew;  // OpenCV's model: no skew, here no distortion
      zero_skew.model = {DistortionModel::kNone, false};
      const CameraCalibration ours =
          refineCamera(obs.model, obs.corners[k], calibrateCameraClosedForm(obs.model, obs.corners[k]), zero_skew);
      const CvCamera cv_cam = cvCalibrate(obs.model, obs.corners[k]);
      const Mat3& a = ours.camera.K;
      const Mat3& b = cv_cam.K;
      EXPECT_NEAR(a(0, 0) / b(0, 0), 1.0, 1e-3) << "seed " << seed << " camera " << k;
      EXPECT_NEAR(a(1, 1) / b(1, 1), 1.0, 1e-3);
      EXPECT_NEAR(a(0, 2), b(0, 2), 0.5);
      EXPECT_NEAR(a(1, 2), b(1, 2), 0.5);
    }
  }
}

// Over 20 seeds the median step-3 errors of T_c1_b and T_c1_c2 are no larger than those of
// OpenCV's calibrateCamera + calibrateRobotWorldHandEye per camera, and the final step
// improves the hand-target pose over steps 1-2 (Figure 3.5).
TEST(CalibOracle, Step3BeatsTheOpenCvPipelineAndImprovesTheHandTargetPose) {
  const SystemParameters truth = thesisRig();
  for (double sigma : {0.1, 0.5}) {
    std::vector<double> ours_t[2], ours_r[2], cv_t[2], cv_r[2];
    double before_t = 0, before_r = 0, after_t = 0, after_r = 0;
    for (unsigned seed = 0; seed < 20; ++seed) {
      const SystemObservations obs = thesisData(sigma, 200 + seed);
      const CalibrationRun run = calibrateSystem(obs, thesisOptions());
      Pose cv_c_b[2];
      for (int k = 0; k < 2; ++k) {
        const CvCamera c = cvCalibrate(obs.model, obs.corners[k]);
        cv_c_b[k] = cvHandEye(c.T_c_t, obs.T_b_g).second;
      }
      const Pose cv_c1_c2 = cv_c_b[0] * cv_c_b[1].inverse();
      const Pose* ours[2] = {&run.final.params.T_c1_b, &run.final.params.T_c1_c2};
      const Pose* cvs[2] = {&cv_c_b[0], &cv_c1_c2};
      const Pose* tru[2] = {&truth.T_c1_b, &truth.T_c1_c2};
      for (int q = 0; q < 2; ++q) {
        ours_t[q].push_back(transErrM(*ours[q], *tru[q]));
        ours_r[q].push_back(rotErrDeg(*ours[q], *tru[q]));
        cv_t[q].push_back(transErrM(*cvs[q], *tru[q]));
        cv_r[q].push_back(rotErrDeg(*cvs[q], *tru[q]));
      }
      before_t += transErrM(run.initial.params.T_t_g, truth.T_t_g);
      before_r += rotErrDeg(run.initial.params.T_t_g, truth.T_t_g);
      after_t += transErrM(run.final.params.T_t_g, truth.T_t_g);
      after_r += rotErrDeg(run.final.params.T_t_g, truth.T_t_g);
    }
    for (int q = 0; q < 2; ++q) {
      const char* name = q == 0 ? "T_c1_b" : "T_c1_c2";
      EXPECT_LE(median(ours_t[q]), median(cv_t[q])) << name << " sigma " << sigma;
      EXPECT_LE(median(ours_r[q]), median(cv_r[q])) << name << " sigma " << sigma;
      std::printf("sigma %.1f %-8s median error: ours %.2f mm %.3f deg, OpenCV %.2f mm %.3f deg\n", sigma, name,
                  1e3 * median(ours_t[q]), median(ours_r[q]), 1e3 * median(cv_t[q]), median(cv_r[q]));
    }
    std::printf("sigma %.1f T_t_g mean error: steps 1-2 %.2f mm %.3f deg, step 3 %.2f mm %.3f deg\n", sigma,
                1e3 * before_t / 20, before_r / 20, 1e3 * after_t / 20, after_r / 20);
    EXPECT_LT(after_t, 0.5 * before_t);
    EXPECT_LT(after_r, 0.5 * before_r);
  }
}

}  // namespace
}  // namespace vgfc::calib
