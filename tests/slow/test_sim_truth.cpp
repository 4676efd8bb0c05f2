// The truth-based summary (hal/sim/truth.hpp) of a scripted run with known errors: a grasp
// 2 mm off in y and turned by 3 deg, a line drawn 2 mm beside the segment between the first two
// dots at 2 N, a plane estimate with a known slope and offset error; and board.pgm.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "hal/sim/pen_model.hpp"
#include "hal/sim/truth.hpp"
#include "io/pgm.hpp"
#include "math/rotation.hpp"
#include "support/sim_harness.hpp"

namespace vgfc {
namespace {

TEST(SimTruth, ScriptedRunWithKnownErrors) {
  const sim::CellScene s = test::quietScene();
  test::SimHarness h;
  ASSERT_TRUE(h.init(s));
  ASSERT_TRUE(h.enable());
  // The grasp: 2 mm along base y and 3 deg of yaw off the nominal one.
  const Pose t_b_o = cell::holderOnTable(s.pen_xy_m, s.pen_yaw_rad);
  Pose grasp = t_b_o * cell::graspInHolder();
  grasp.linear() = rotationFromAngleAxis(Vec3(0, 0, 3.0 * kRadPerDeg)) * grasp.linear();
  grasp.translation().y() += 0.002;
  Pose pre = grasp;
  pre.translation().z() += 0.05;
  ASSERT_TRUE(h.moveTo(pre, 1.5));
  ASSERT_TRUE(h.moveTo(grasp, 1.0, 1.0));
  h.world().setPhase("grasp");
  h.hal.gripper->setClosed(true);
  h.tick();
  const Pose t_g_p = h.world().truth().T_g_p;
  EXPECT_FALSE(h.world().inContact());  // the holder is beside the board
  ASSERT_TRUE(h.moveTo(pre, 1.0));      // out of the holder, above the board's height

  // The line: from dot 0 towards dot 1, 2 mm to the side away from dot 2, the tip 5 mm deep.
  const Vec2 a = s.dots_xy_m[0], b = s.dots_xy_m[1];
  const Vec2 dir = (b - a).normalized();
  Vec2 side(-dir.y(), dir.x());
  if (side.dot(s.dots_xy_m[2] - a) > 0) side = -side;
  auto toolAt = [&](const Vec2& xy, double depth) {
    const Vec3 tip(xy.x(), xy.y(), s.plane.height(xy.x(), xy.y()) - depth);
    const Pose down = cell::pointingDown(Vec3::Zero(), 0.0);
    return cell::pointingDown(tip - down.linear() * t_g_p.translation(), 0.0);
  };
  const Vec2 start = a + 0.002 * side;
  ASSERT_TRUE(h.moveTo(toolAt(start, -0.02), 1.5));
  ASSERT_TRUE(h.moveTo(toolAt(start, 0.005), 1.0, 0.5));
  h.world().setPhase("draw");
  const double length = (b - a).norm();
  const int n = static_cast<int>(length / 0.02 / 0.004);  // 2 cm/s
  for (int k = 1; k <= n; ++k) {
    Joints q;
    ASSERT_EQ(h.robot.inverse(toolAt(start + dir * (length * k / n), 0.005), h.q_cmd, &q), IkStatus::kOk);
    h.q_cmd = q;
    h.tick();
  }
  h.run(0.5);  // the lag catches up: the tip ends on dot 1's side line
  h.world().setPhase("retract");
  ASSERT_TRUE(h.moveTo(toolAt(b + 0.002 * side, -0.02), 1.0));

  nlohmann::json summary;
  summary["draw"]["force_ref_n"] = 2.0;
  const Vec3 est(s.plane.p1 + 0.01, s.plane.p2, s.plane.p4 + 0.001);
  summary["plane"]["estimate"] = {est.x(), est.y(), est.z()};
  sim::summarizeTruth(h.world(), &summary);

  const nlohmann::json& g = summary["grasp"];
  ASSERT_TRUE(g["grasped"].get<bool>());
  // In the holder's frame: x_o is +y_b at yaw 0.
  EXPECT_NEAR(g["pos_err_mm"][0].get<double>(), 2.0, 0.05);
  EXPECT_NEAR(g["pos_err_mm"][1].get<double>(), 0.0, 0.05);
  EXPECT_NEAR(g["pos_err_mm"][2].get<double>(), 0.0, 0.05);
  EXPECT_NEAR(g["yaw_err_deg"].get<double>(), 3.0, 0.01);

  const nlohmann::json& d = summary["draw"];
  // The vertical pen's felt sphere touches the slightly tilted board r (a - n) from its end
  // (hal/sim/contact): that much of the 2 mm is across the line, away from it or towards it.
  const Vec3 axis = (h.world().toolPose() * t_g_p).linear().col(2);
  const Vec3 touch = sim::kPenTipRadius_m * (axis - s.plane.upNormal());
  const double expected_mm = 2.0 + 1e3 * side.dot(touch.head<2>());
  EXPECT_NEAR(d["line_rms_dev_mm"].get<double>(), expected_mm, 0.1);
  EXPECT_NEAR(d["line_max_dev_mm"].get<double>(), expected_mm, 0.15);
  EXPECT_NEAR(d["dot_err_mm"][0].get<double>(), expected_mm, 0.15);
  EXPECT_NEAR(d["dot_err_mm"][1].get<double>(), expected_mm, 0.15);
  // The true pen's axis against the true normal: the vertical pen on the board's tilt.
  EXPECT_NEAR(d["pen_axis_err_deg"]["max"].get<double>(), s.plane.tilt() * kDegPerRad, 0.05);
  EXPECT_GT(d["dot_max_err_mm"].get<double>(), 50.0);  // dots 2 and 3 were never drawn to
  // In contact all the "draw" phase, at k_z 5 mm = 2 N, give or take the friction's tilt.
  EXPECT_EQ(d["contact_lost_s"].get<double>(), 0.0);
  EXPECT_LT(d["force_rms_err_n"].get<double>(), 0.02);
  EXPECT_LT(d["force_max_overshoot_n"].get<double>(), 0.03);
  EXPECT_NEAR(d["truth_draw_s"].get<double>(), n * 0.004 + 0.5, 0.01);

  const nlohmann::json& p = summary["plane"];
  EXPECT_EQ(p["truth"][0].get<double>(), s.plane.p1);
  const Vec3 n_est = Vec3(-est.x(), -est.y(), 1).normalized(), n_true = s.plane.upNormal();
  EXPECT_NEAR(p["slope_err_deg"].get<double>(), std::acos(n_est.dot(n_true)) * kDegPerRad, 1e-6);
  Vec2 c = Vec2::Zero();
  for (const Vec2& dot : s.dots_xy_m) c += dot / static_cast<double>(s.dots_xy_m.size());
  EXPECT_NEAR(p["offset_err_mm"].get<double>(), std::abs(0.01 * c.x() + 0.001) * 1e3, 1e-9);

  // The ink as a PGM: the raster's size, dark along the line, white elsewhere.
  char dir_name[] = "/tmp/vgfc-truth-XXXXXX";
  ASSERT_NE(mkdtemp(dir_name), nullptr);
  const std::string path = std::string(dir_name) + "/board.pgm";
  std::string err;
  ASSERT_TRUE(sim::writeBoardImage(h.world(), path, &err)) << err;
  const io::PgmImage img = io::readPgm(path);
  EXPECT_EQ(img.width, h.world().ink().view().width);
  EXPECT_EQ(img.height, h.world().ink().view().height);
  const sim::RasterLayer layer = h.world().ink().layer();
  auto texel = [&](const Vec2& xy) {
    const Vec2 uv = h.world().baseToBoard(xy);
    return img.view().at(static_cast<int>((uv.x() - layer.origin_m.x()) / layer.texel_m),
                         static_cast<int>((uv.y() - layer.origin_m.y()) / layer.texel_m));
  };
  EXPECT_LT(texel(0.5 * (a + b) + 0.002 * side), 160);   // on the line
  EXPECT_EQ(texel(0.5 * (a + b) - 0.004 * side), 255);   // 4 mm on the other side of the segment
  unlink(path.c_str());
  rmdir(dir_name);
}

}  // namespace
}  // namespace vgfc
