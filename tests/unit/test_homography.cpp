// src/camera/homography: the normalised DLT of (2.33) and its refinement, against exact data,
// degenerate input and OpenCV's findHomography as an oracle.
#include <gtest/gtest.h>

#include <array>
#include <opencv2/calib3d.hpp>

#include "base/heap.hpp"
#include "camera/homography.hpp"
#include "camera/pinhole.hpp"
#include "support/random.hpp"

namespace vgfc {
namespace {

// A random plane seen by a camera: plane points in metres and their exact images.
struct PlaneView {
  std::array<Vec2, 48> plane;
  std::array<Vec2, 48> image;
  Mat3 h_true;
};

PlaneView makeView(test::Rng& rng, int n) {
  Camera cam;
  cam.K = intrinsicMatrix(820, 850, -1.3, 160, 120);
  const Pose t_c_p = makePose(rotationFromAngleAxis(rng.unitVector() * rng.uniform(0.0, 0.8)),
                              Vec3(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(1.5, 2.0)));
  PlaneView v;
  for (int i = 0; i < n; ++i) {
    v.plane[i] = Vec2(rng.uniform(-0.08, 0.08), rng.uniform(-0.05, 0.05));
    v.image[i] = project(cam, t_c_p * Vec3(v.plane[i].x(), v.plane[i].y(), 0.0));
  }
  Mat3 rt;
  rt << t_c_p.linear().col(0), t_c_p.linear().col(1), t_c_p.translation();
  v.h_true = cam.K * rt;  // (2.2)
  v.h_true /= v.h_true.norm();
  if (v.h_true(2, 2) < 0) v.h_true = -v.h_true;
  return v;
}

TEST(Homography, DltIsExactOnNoiseFreeData) {
  test::Rng rng(21);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = rng.integer(4, 48);
    const PlaneView v = makeView(rng, n);
    Mat3 h;
    ASSERT_EQ(homographyDlt(v.plane.data(), v.image.data(), n, &h), HomographyStatus::kOk);
    EXPECT_LT((h - v.h_true).norm(), 1e-9);
    for (int i = 0; i < n; ++i) EXPECT_LT((applyHomography(h, v.plane[i]) - v.image[i]).norm(), 1e-9);
  }
}

TEST(Homography, RejectsDegenerateInput) {
  Mat3 h = Mat3::Identity();
  std::array<Vec2, 4> p{Vec2(0, 0), Vec2(1, 0), Vec2(2, 0), Vec2(0, 1)};  // three collinear
  std::array<Vec2, 4> q{Vec2(10, 10), Vec2(20, 10), Vec2(30, 10), Vec2(10, 20)};
  EXPECT_EQ(homographyDlt(p.data(), q.data(), 3, &h), HomographyStatus::kTooFewPoints);
  EXPECT_EQ(homographyDlt(p.data(), q.data(), 4, &h), HomographyStatus::kDegenerate);
  std::array<Vec2, 4> same{Vec2(1, 1), Vec2(1, 1), Vec2(1, 1), Vec2(1, 1)};
  EXPECT_EQ(homographyDlt(same.data(), q.data(), 4, &h), HomographyStatus::kDegenerate);
  std::array<Vec2, 4> good{Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
  std::array<Vec2, 4> nan{Vec2(0, 0), Vec2(1, 0), Vec2(NAN, 1), Vec2(0, 1)};
  EXPECT_EQ(homographyDlt(good.data(), nan.data(), 4, &h), HomographyStatus::kDegenerate);
  EXPECT_EQ(h, Mat3::Identity());  // untouched
}

TEST(Homography, RefinementMatchesOpenCvAndBeatsDlt) {
  test::Rng rng(22);
  double worse = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 48;
    PlaneView v = makeView(rng, n);
    std::vector<cv::Point2f> src, dst;
    for (int i = 0; i < n; ++i) {
      v.image[i] += Vec2(rng.normal(0.3), rng.normal(0.3));
      src.emplace_back(v.plane[i].x(), v.plane[i].y());
      dst.emplace_back(v.image[i].x(), v.image[i].y());
    }
    Mat3 h;
    ASSERT_EQ(homographyDlt(v.plane.data(), v.image.data(), n, &h), HomographyStatus::kOk);
    auto rmsOf = [&](const Mat3& m) {
      double s = 0;
      for (int i = 0; i < n; ++i) s += (applyHomography(m, v.plane[i]) - v.image[i]).squaredNorm();
      return std::sqrt(s / n);
    };
    const double rms_dlt = rmsOf(h);
    double rms = 0;
    ASSERT_EQ(refineHomography(v.plane.data(), v.image.data(), n, &h, 20, &rms), HomographyStatus::kOk);
    EXPECT_NEAR(rms, rmsOf(h), 1e-12);
    EXPECT_LE(rms, rms_dlt + 1e-12);
    // OpenCV's least-squares homography (method 0 = all points, LM-refined).
    const cv::Mat hc = cv::findHomography(src, dst, 0);
    Mat3 ho;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) ho(r, c) = hc.at<double>(r, c);
    const double rms_cv = rmsOf(ho);
    EXPECT_LE(rms, rms_cv + 1e-6);
    worse = std::max(worse, rms - rms_cv);
  }
  RecordProperty("max_rms_excess_over_opencv_px", std::to_string(worse));
}

TEST(Homography, NoAllocation) {
  test::Rng rng(23);
  PlaneView v = makeView(rng, 48);
  for (auto& x : v.image) x += Vec2(rng.normal(0.2), rng.normal(0.2));
  Mat3 h;
  heap::Probe probe;
  ASSERT_EQ(homographyDlt(v.plane.data(), v.image.data(), 48, &h), HomographyStatus::kOk);
  ASSERT_EQ(refineHomography(v.plane.data(), v.image.data(), 48, &h), HomographyStatus::kOk);
  EXPECT_EQ(probe.count(), 0u);
}

}  // namespace
}  // namespace vgfc
