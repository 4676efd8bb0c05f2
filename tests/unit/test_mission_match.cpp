// The board's dots across the two cameras (mission/board_dots): dots projected through the
// default rig with pixel noise, among the holder's marks, the gripper's dots and blobs seen by
// one camera only; pairs along one epipolar line; the plane test; bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "base/heap.hpp"
#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "mission/draw/board_dots.hpp"
#include "support/random.hpp"

using namespace vgfc;
using namespace vgfc::mission;
using namespace vgfc::mission::draw;

namespace {

const StereoRig& rig() {
  static const StereoRig r = cell::defaultRig();
  return r;
}

Vec3 onPlane(double x, double y, const Vec3& p = cell::thesisBoardPlane()) { return Vec3(x, y, p.x() * x + p.y() * y + p.z()); }

void addBlob(BlobList* list, const Vec2& uv, int area = 6) {
  BlobCandidate& c = list->blob[static_cast<std::size_t>(list->count++)];
  c.centroid_px = uv;
  c.area_px = area;
  list->status = AcquireStatus::kOk;
}

struct Views {
  BlobList l1, l2;
  void add(const Vec3& x, test::Rng& rng, double noise_px = 0.05, int area = 6) {
    addBlob(&l1, rig().projectBase(0, x) + Vec2(rng.normal(noise_px), rng.normal(noise_px)), area);
    addBlob(&l2, rig().projectBase(1, x) + Vec2(rng.normal(noise_px), rng.normal(noise_px)), area);
  }
};

// The index of the found dot nearest x, and its distance.
double nearestFound(const BoardDots& d, const Vec3& x) {
  double best = 1e9;
  for (const BoardDot& b : d.dot) best = std::min(best, (b.X_b - x).norm());
  return best;
}

}  // namespace

TEST(BoardDots, FitPlaneRecoversAnExactPlane) {
  const Vec3 p(-0.05, 0.02, 1.24);
  Vec3 pts[5];
  test::Rng rng(3);
  for (Vec3& q : pts) q = onPlane(rng.uniform(0.9, 1.2), rng.uniform(-0.1, 0.1), p);
  Vec3 fit;
  double rms = 1.0;
  ASSERT_TRUE(fitPlane(pts, 5, &fit, &rms));
  EXPECT_NEAR((fit - p).norm(), 0.0, 1e-12);
  EXPECT_NEAR(rms, 0.0, 1e-12);
  const Vec3 line[3] = {Vec3(1, 0, 1), Vec3(1.1, 0.1, 1), Vec3(1.2, 0.2, 1)};
  EXPECT_FALSE(fitPlane(line, 3, &fit));
  EXPECT_FALSE(fitPlane(pts, 2, &fit));
}

TEST(BoardDots, FindsEveryDotAmongTheOtherBlobs) {
  test::Rng rng(21);
  for (int trial = 0; trial < 40; ++trial) {
    Views v;
    std::vector<Vec3> truth;
    const int n = 2 + trial % 7;
    // Dots at least 3 cm apart, where the cameras see the tool.
    while (static_cast<int>(truth.size()) < n) {
      const Vec3 x = onPlane(rng.uniform(0.9, 1.2), rng.uniform(-0.11, 0.11));
      bool far = true;
      for (const Vec3& t : truth) far = far && (t - x).head<2>().norm() > 0.03;
      if (far) truth.push_back(x);
    }
    for (const Vec3& x : truth) v.add(x, rng);
    // The holder (its marks and the pen's ring) next to the board, the gripper's dots above.
    const Pose holder = cell::holderOnTable(Vec2(1.05, 0.22), 0.3);
    for (const Vec2& m : cell::holderMarks()) v.add(holder * Vec3(m.x(), m.y(), 0.0), rng);
    const Pose grip = cell::pointingDown(Vec3(0.8, 0.0, 1.34), 0.0);
    for (const Vec3& d : cell::gripperDots()) v.add(grip * d, rng, 0.05, 3);
    ExclusionDisc disc{Vec2(1.05, 0.22), 0.07};
    BoardDots d;
    EXPECT_EQ(findBoardDots(rig(), v.l1, v.l2, nullptr, nullptr, &disc, 1, BoardDotParams{}, 2, &d), BoardDotStatus::kOk)
        << "trial " << trial << ": " << d.dot.size() << " of " << n;
    EXPECT_EQ(d.dot.size(), n) << "trial " << trial;
    for (const Vec3& x : truth) EXPECT_LT(nearestFound(d, x), 0.003) << "trial " << trial;
    EXPECT_EQ(d.off_plane, 0);
  }
}

TEST(BoardDots, ABlobOneCameraSeesIsNoDot) {
  test::Rng rng(30);
  Views v;
  v.add(onPlane(0.95, -0.05), rng);
  v.add(onPlane(1.1, 0.08), rng);
  addBlob(&v.l1, Vec2(280.0, 30.0));  // nothing in camera 2 on its epipolar line
  addBlob(&v.l2, Vec2(30.0, 220.0));
  BoardDots d;
  EXPECT_EQ(findBoardDots(rig(), v.l1, v.l2, nullptr, nullptr, nullptr, 0, BoardDotParams{}, 2, &d), BoardDotStatus::kOk);
  EXPECT_EQ(d.dot.size(), 2);
  EXPECT_EQ(d.pairs, 2);
}

TEST(BoardDots, DotsOnOneEpipolarLineWithAPartnerMissing) {
  // Two dots at one X: their images lie on (nearly) one epipolar line. Camera 2 misses one;
  // the other camera-1 blob could pair with the remaining one, but that pair triangulates
  // centimetres off the board's height and is refused.
  test::Rng rng(4);
  const Vec3 a = onPlane(1.0, -0.08), b = onPlane(1.0, 0.06), c = onPlane(1.15, 0.0), e = onPlane(0.92, 0.02);
  Views v;
  v.add(a, rng);
  v.add(c, rng);
  v.add(e, rng);
  addBlob(&v.l1, rig().projectBase(0, b));  // b in camera 1 only
  BoardDots d;
  EXPECT_EQ(findBoardDots(rig(), v.l1, v.l2, nullptr, nullptr, nullptr, 0, BoardDotParams{}, 2, &d), BoardDotStatus::kOk);
  EXPECT_EQ(d.dot.size(), 3);
  for (const Vec3& x : {a, c, e}) EXPECT_LT(nearestFound(d, x), 0.003);
  EXPECT_GT(nearestFound(d, b), 0.01);
}

TEST(BoardDots, AWrongPairOffThePlaneIsDropped) {
  // Five dots and a pair inside the height band but 2 cm above the board (a mark on something
  // standing on it): the plane test drops it.
  test::Rng rng(8);
  Views v;
  const Vec3 dots[] = {onPlane(0.92, -0.1), onPlane(0.95, 0.08), onPlane(1.1, -0.05), onPlane(1.18, 0.1),
                       onPlane(1.05, 0.0)};
  for (const Vec3& x : dots) v.add(x, rng);
  v.add(onPlane(1.0, -0.02) + Vec3(0, 0, 0.02), rng);
  BoardDots d;
  EXPECT_EQ(findBoardDots(rig(), v.l1, v.l2, nullptr, nullptr, nullptr, 0, BoardDotParams{}, 2, &d), BoardDotStatus::kOk);
  EXPECT_EQ(d.dot.size(), 5);
  EXPECT_EQ(d.off_plane, 1);
  for (const Vec3& x : dots) EXPECT_LT(nearestFound(d, x), 0.003);
  EXPECT_LT(d.plane_rms_m, 0.001);
}

TEST(BoardDots, SkippedBlobsAndExclusionDiscsAreNotDots) {
  test::Rng rng(9);
  Views v;
  v.add(onPlane(0.95, 0.0), rng);
  v.add(onPlane(1.15, 0.05), rng);
  v.add(onPlane(1.05, -0.1), rng);
  bool skip1[kMaxCandidates] = {false, true, false};
  BoardDots d;
  EXPECT_EQ(findBoardDots(rig(), v.l1, v.l2, skip1, nullptr, nullptr, 0, BoardDotParams{}, 2, &d), BoardDotStatus::kOk);
  EXPECT_EQ(d.dot.size(), 2);
  ExclusionDisc disc{Vec2(1.05, -0.1), 0.05};
  EXPECT_EQ(findBoardDots(rig(), v.l1, v.l2, skip1, nullptr, &disc, 1, BoardDotParams{}, 2, &d), BoardDotStatus::kTooFew);
  EXPECT_EQ(d.dot.size(), 1);
}

TEST(BoardDots, TooManyTooFewSteepAndBadInput) {
  test::Rng rng(10);
  Views many;
  for (int i = 0; i < kMaxBoardDots + 2; ++i) many.add(onPlane(0.9 + 0.03 * i, 0.1 * std::sin(i)), rng);
  BoardDots d;
  EXPECT_EQ(findBoardDots(rig(), many.l1, many.l2, nullptr, nullptr, nullptr, 0, BoardDotParams{}, 2, &d),
            BoardDotStatus::kTooMany);
  EXPECT_EQ(d.dot.size(), kMaxBoardDots);
  Views one;
  one.add(onPlane(1.0, 0.0), rng);
  EXPECT_EQ(findBoardDots(rig(), one.l1, one.l2, nullptr, nullptr, nullptr, 0, BoardDotParams{}, 2, &d),
            BoardDotStatus::kTooFew);
  // Three dots on a plane 10 deg steeper than the steepest board the survey takes: not a board
  // lying on the table.
  const double tilt = BoardDotParams{}.max_tilt_rad + 10.0 * kRadPerDeg;
  const Vec3 steep(std::tan(tilt), 0.0, 1.19 - std::tan(tilt) * 1.05);
  Views s;
  s.add(onPlane(1.0, -0.05, steep), rng);
  s.add(onPlane(1.1, 0.05, steep), rng);
  s.add(onPlane(1.0, 0.08, steep), rng);
  BoardDotParams wide;
  wide.min_z_m = 1.0;
  wide.max_z_m = 1.4;
  EXPECT_EQ(findBoardDots(rig(), s.l1, s.l2, nullptr, nullptr, nullptr, 0, wide, 2, &d), BoardDotStatus::kSteep);
  BoardDotParams bad;
  bad.max_z_m = bad.min_z_m;
  EXPECT_EQ(findBoardDots(rig(), s.l1, s.l2, nullptr, nullptr, nullptr, 0, bad, 2, &d), BoardDotStatus::kBadInput);
  EXPECT_EQ(findBoardDots(rig(), s.l1, s.l2, nullptr, nullptr, nullptr, 1, BoardDotParams{}, 2, &d),
            BoardDotStatus::kBadInput);
}

TEST(BoardDots, AllocatesNothing) {
  test::Rng rng(12);
  Views v;
  for (int i = 0; i < 8; ++i) v.add(onPlane(0.9 + 0.04 * i, 0.1 * std::cos(2 * i)), rng);
  BoardDots d;
  heap::Probe probe;
  findBoardDots(rig(), v.l1, v.l2, nullptr, nullptr, nullptr, 0, BoardDotParams{}, 2, &d);
  EXPECT_EQ(probe.count(), 0u);
}
