// vgfc-calibrate (tools/calibrate/command) end to end on rendered datasets: the thesis rig at
// 640 x 480 (K doubled, the same field of view) and the thesis' 8 x 6 target, whose half-turn
// symmetry the robot motion resolves; then every bad input: exit 2, a message naming the
// problem, and no calib.json.
// The images come from the test renderer (calib_render.hpp) until hal/sim/render.hpp lands.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "base/units.hpp"
#include "tools/calibrate/command.hpp"
#include "calib/thesis_rig.hpp"
#include "support/calib_render.hpp"
#include "io/calib_file.hpp"
#include "io/dataset.hpp"
#include "io/file.hpp"
#include "io/pgm.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {
namespace {

namespace fs = std::filesystem;

// The thesis rig at 640 x 480; with `skew` its printed K's skew (-2.6 and 4.6 px there), else
// none (a real camera's, vgfc-calibrate's default model).
SystemParameters renderRig(bool skew = false) {
  SystemParameters p = thesisRig();
  for (int k = 0; k < 2; ++k) {
    p.cam[k].K.topRows<2>() *= 2.0;
    if (!skew) p.cam[k].K(0, 1) = 0.0;
  }
  return p;
}

void writeDataset(const std::string& dir, const std::vector<Pose>& poses, bool blank = false, bool skew = false) {
  const SystemParameters rig = renderRig(skew);
  const ChessboardTarget t = thesisTarget();
  io::DatasetWriter w(dir, t);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    io::PgmImage img[2];
    for (int k = 0; k < 2; ++k) {
      const Pose T_c_b = k == 0 ? rig.T_c1_b : Pose(rig.T_c1_c2.inverse() * rig.T_c1_b);
      img[k] = test::renderChessboard(rig.cam[k], T_c_b * poses[i] * rig.T_t_g.inverse(), t, 640, 480, 2.0, 10 * i + k);
      if (blank) std::fill(img[k].pixels.begin(), img[k].pixels.end(), 128);
    }
    w.add(static_cast<int>(i), poses[i], img[0].view(), img[1].view());
  }
  w.commit();
}

struct ToolRun {
  int code;
  std::string log;
};

ToolRun calibrate(const std::string& dataset, const std::string& out, std::vector<const char*> options = {}) {
  std::ostringstream log;
  std::vector<const char*> argv = {"vgfc-calibrate", dataset.c_str(), "-o", out.c_str()};
  argv.insert(argv.end(), options.begin(), options.end());
  const int code = runCalibrateCommand(static_cast<int>(argv.size()), argv.data(), log, log);
  return {code, log.str()};
}

// One rendered dataset of the study poses for all tests (rendering is the slow part).
class CalibTool : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/vgfc-test-calib-tool.XXXXXX";
    root_ = mkdtemp(tmpl);
    writeDataset(root_ + "/good", thesisStudyPoses());
    writeDataset(root_ + "/skewed", thesisStudyPoses(), false, true);
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  // A copy of the good dataset to spoil.
  std::string copy(const std::string& name) {
    const std::string d = root_ + "/" + name;
    fs::copy(root_ + "/good", d, fs::copy_options::recursive);
    return d;
  }
  static std::string root_;
};
std::string CalibTool::root_;

// The thesis' model (--skew --no-distortion) on the thesis' skewed cameras within the
// specification (focal lengths 0.5 %, principal points 3 px, T_c1_b 5 mm and 0.3 deg), and the
// defaults (k1, k2, no skew) on the same rig without skew: the specification but for the
// principal points, which on these narrow lenses (22 deg across) trade off against k1, k2 and
// are then only as good as their stated sigma (1.5-3 px): within 3 sigma.
TEST_F(CalibTool, CalibratesTheRenderedRigWithinTheSpecification) {
  for (bool skew : {false, true}) {
    const std::string out = root_ + (skew ? "/calib_skew.json" : "/calib.json");
    const ToolRun r = skew ? calibrate(root_ + "/skewed", out, {"--skew", "--no-distortion"}) : calibrate(root_ + "/good", out);
    ASSERT_EQ(r.code, 0) << r.log;
    const io::CalibrationFile c = io::readCalibration(out);
    const SystemParameters truth = renderRig(skew);
    for (int k = 0; k < 2; ++k) {
      EXPECT_NEAR(c.rig.cam[k].K(0, 0) / truth.cam[k].K(0, 0), 1.0, 0.005) << r.log;
      EXPECT_NEAR(c.rig.cam[k].K(1, 1) / truth.cam[k].K(1, 1), 1.0, 0.005);
      EXPECT_NEAR(c.rig.cam[k].K(0, 2), truth.cam[k].K(0, 2), skew ? 3.0 : 3.0 * c.sigma.cam[k](3));
      EXPECT_NEAR(c.rig.cam[k].K(1, 2), truth.cam[k].K(1, 2), skew ? 3.0 : 3.0 * c.sigma.cam[k](4));
    }
    const PoseDistance d = poseDistance(c.rig.T_c1_b, truth.T_c1_b);
    EXPECT_LT(d.translation_m, 0.005) << r.log;
    EXPECT_LT(d.rotation_rad * kDegPerRad, 0.3);
    EXPECT_LT(c.rms_px, 0.3);
    EXPECT_EQ(c.rig.width, 640);
    EXPECT_EQ(r.log.find("unmodelled skew"), std::string::npos) << r.log;
    for (int k = 0; k < 2; ++k)
      std::printf("  camera %d: u0 %.2f (truth %.2f, sigma %.2f), v0 %.2f (%.2f, %.2f), k1 %.4f k2 %.4f\n", k + 1, c.rig.cam[k].K(0, 2),
                  truth.cam[k].K(0, 2), c.sigma.cam[k](3), c.rig.cam[k].K(1, 2), truth.cam[k].K(1, 2), c.sigma.cam[k](4), c.rig.cam[k].k1,
                  c.rig.cam[k].k2);
    for (const CandidateScore& cs : c.candidates)
      std::printf("  %s %.4f deg: %.4f px%s\n", toString(cs.model), cs.prior_rad * kDegPerRad, cs.holdout_rms_px, cs.chosen ? " <-" : "");
    std::printf("rendered rig%s: rms %.3f px, held-out %.3f px (%s), alpha1 %.2f (truth %.2f), u01 %.2f (%.2f), T_c1_b off by %.2f mm "
                "%.3f deg\n",
                skew ? " (skew, thesis model)" : "", c.rms_px, c.holdout_rms_px, toString(c.robot_error), c.rig.cam[0].K(0, 0),
                truth.cam[0].K(0, 0), c.rig.cam[0].K(0, 2), truth.cam[0].K(0, 2), d.translation_m * 1e3, d.rotation_rad * kDegPerRad);
  }
}

// The thesis' skewed cameras with the skew held at 0: the score test names the skew (the
// principal points and T_c1_b take up the shear otherwise), on stderr and in the report, and
// the rms it predicts is the one the fit with the skew reaches (the same robot error model).
TEST_F(CalibTool, AnUnmodelledSkewIsNamed) {
  const std::string out = root_ + "/calib_noskew.json", report = root_ + "/report_noskew";
  const ToolRun r = calibrate(root_ + "/skewed", out, {"--no-distortion", "--robot-error", "exact", "--report", report.c_str()});
  ASSERT_EQ(r.code, 0) << r.log;
  const std::string says = "warning: the residuals show an unmodelled skew (a sheared pixel grid): --skew would lower the rms from ";
  const std::size_t at = r.log.find(says);
  ASSERT_NE(at, std::string::npos) << r.log;
  double before = 0.0, predicted = 0.0;
  ASSERT_EQ(std::sscanf(r.log.c_str() + at + says.size(), "%lf px to %lf px", &before, &predicted), 2) << r.log;
  const ToolRun s = calibrate(root_ + "/skewed", root_ + "/calib_withskew.json", {"--no-distortion", "--robot-error", "exact", "--skew"});
  ASSERT_EQ(s.code, 0) << s.log;
  const double refit = io::readCalibration(root_ + "/calib_withskew.json").rms_px;
  EXPECT_NEAR(before, io::readCalibration(out).rms_px, 1e-3);
  EXPECT_NEAR(predicted, refit, 0.05 * refit) << r.log;
  EXPECT_GT(before - refit, 0.05 * before);
  std::printf("skew held at 0: rms %.4f px, predicted with the skew %.4f px, refitted with it %.4f px\n", before, predicted, refit);
  std::ifstream md(report + "/report.md");
  std::stringstream text;
  text << md.rdbuf();
  EXPECT_NE(text.str().find("**(unmodelled skew: the pixel grid is sheared, --skew)**"), std::string::npos) << text.str();
}

void writeImage(const std::string& path, int w, int h, std::uint8_t grey) {
  io::PgmImage img;
  img.width = w, img.height = h;
  img.pixels.assign(static_cast<std::size_t>(w) * h, grey);
  io::writePgm(path, img.view());
}

void expectRefused(const ToolRun& r, const std::string& out, const std::string& message) {
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_NE(r.log.find(message), std::string::npos) << r.log;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CalibTool, TruncatedImageIsRefusedByName) {
  const std::string d = copy("truncated");
  const std::string img = d + "/cam1/002.pgm";
  const std::string bytes = io::readFile(img);
  std::ofstream(img, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expectRefused(calibrate(d, d + "/calib.json"), d + "/calib.json", "cam1/002.pgm: truncated PGM");
}

TEST_F(CalibTool, MissingImageIsRefusedByName) {
  const std::string d = copy("missing");
  fs::remove(d + "/cam2/005.pgm");
  expectRefused(calibrate(d, d + "/calib.json"), d + "/calib.json", "cam2/005.pgm: cannot open");
}

TEST_F(CalibTool, NanInPosesIsRefusedWithFileAndLine) {
  const std::string d = copy("nan");
  std::string csv = io::readFile(d + "/poses.csv");
  const std::size_t line3 = csv.find('\n', csv.find('\n', csv.find('\n') + 1) + 1);  // end of line 3
  const std::size_t last_comma = csv.rfind(',', line3);
  csv.replace(last_comma + 1, line3 - last_comma - 1, "nan");
  std::ofstream(d + "/poses.csv") << csv;
  expectRefused(calibrate(d, d + "/calib.json"), d + "/calib.json", "poses.csv:3: field 'tz' is not a finite number");
}

TEST_F(CalibTool, BadTargetJsonIsRefusedByKey) {
  const std::string d = copy("target");
  std::ofstream(d + "/target.json") << R"({"inner_corners": [8, 6], "square": 0.016})";
  expectRefused(calibrate(d, d + "/calib.json"), d + "/calib.json", "target.json: square: unknown key");
}

TEST_F(CalibTool, TooFewViewsAreRefused) {
  const std::vector<Pose> all = thesisStudyPoses();
  const std::string d = root_ + "/two";
  writeDataset(d, {all[0], all[1]});
  expectRefused(calibrate(d, d + "/calib.json"), d + "/calib.json", "need at least 3");
}

TEST_F(CalibTool, TargetNotFoundAnywhereIsRefused) {
  const std::vector<Pose> all = thesisStudyPoses();
  const std::string d = root_ + "/blank";
  writeDataset(d, {all[0], all[1], all[2]}, true);
  const ToolRun r = calibrate(d, d + "/calib.json", {"--detector", "classic"});
  expectRefused(r, d + "/calib.json", "the target was not found in any image");
  EXPECT_NE(r.log.find("cam2/001.pgm: target not found, skipped"), std::string::npos) << r.log;
}

TEST_F(CalibTool, RotationsAboutOneAxisAreRefusedAsParallel) {
  // The target turned about one vertical line through its centre: every relative rotation has
  // the same axis, which leaves T_t_g unobservable (2.7).
  const Pose p0 = thesisStudyPoses()[0];
  const SystemParameters rig = renderRig();
  const Vec3 c = (p0 * rig.T_t_g.inverse()) * Vec3(0.056, 0.04, 0);
  std::vector<Pose> poses;
  for (double deg : {-30.0, -15.0, 0.0, 15.0, 30.0}) {
    const Mat3 r = rotationFromAngleAxis(Vec3(0, 0, deg * kRadPerDeg));
    poses.push_back(makePose(r, c - r * c) * p0);
  }
  const std::string d = root_ + "/parallel";
  writeDataset(d, poses);
  expectRefused(calibrate(d, d + "/calib.json"), d + "/calib.json", "parallel");
}

TEST_F(CalibTool, ShuffledPosesAreRefusedAsImplausible) {
  // poses.csv's rows rotated by one against the images: every pose belongs to another view.
  const std::string d = copy("shuffled");
  std::istringstream in(io::readFile(d + "/poses.csv"));
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> index, values;
  while (std::getline(in, line)) {
    index.push_back(line.substr(0, line.find(',')));
    values.push_back(line.substr(line.find(',')));
  }
  std::ofstream csv(d + "/poses.csv");
  csv << header << "\n";
  for (std::size_t i = 0; i < index.size(); ++i) csv << index[i] << values[(i + 1) % values.size()] << "\n";
  csv.close();
  // The exact model without folds: refused on the fit alone (rms above 1 % of the diagonal).
  expectRefused(calibrate(d, d + "/calib.json", {"--robot-error", "exact", "--folds", "0"}), d + "/calib.json",
                "are the poses in image order");
}

TEST_F(CalibTool, ADetectorThatFindsTheTargetInFewerThanHalfTheImagesIsRefused) {
  const std::string d = copy("few");
  int n = 0, blanked = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d + "/cam1")) ++n;
  for (const auto& e : fs::directory_iterator(d + "/cam1"))
    if (2 * blanked <= n) {
      writeImage(e.path().string(), 640, 480, 128);
      ++blanked;
    }
  expectRefused(calibrate(d, d + "/calib.json", {"--detector", "classic"}), d + "/calib.json",
                "the classic detector found the target in only 3 of 8 images (fewer than half)");
}

TEST_F(CalibTool, ImagesTooSmallForAnyTargetAreRefusedNotAborted) {
  // OpenCV throws on a 1 x 1 image; the tool refuses it first and names the image.
  const std::string d = copy("tiny");
  for (const char* cam : {"/cam1", "/cam2"})
    for (const auto& e : fs::directory_iterator(d + cam)) writeImage(e.path().string(), 1, 1, 0);
  const ToolRun r = calibrate(d, d + "/calib.json");
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_NE(r.log.find("cam1/000.pgm: a 1x1 image is too small"), std::string::npos) << r.log;
  EXPECT_FALSE(fs::exists(d + "/calib.json"));
}

TEST_F(CalibTool, CheckHalvesNeedsARobotDataset) {
  const std::string d = root_ + "/camera_only";
  fs::create_directories(d);
  fs::copy(root_ + "/good/cam1", d + "/cam1", fs::copy_options::recursive);
  fs::copy_file(root_ + "/good/target.json", d + "/target.json");
  expectRefused(calibrate(d, d + "/calib.json", {"--check-halves"}), d + "/calib.json", "--check-halves needs a robot dataset");
}

TEST_F(CalibTool, HelpListsEveryOption) {
  std::ostringstream out, log;
  const char* argv[] = {"vgfc-calibrate", "--help"};
  EXPECT_EQ(runCalibrateCommand(2, argv, out, log), 0);
  for (const char* o : {"-o FILE", "--detector", "--distortion-model", "--no-distortion", "--skew", "--robot-error", "--folds",
                        "--fit-target-scale", "--check-halves", "--loss", "--loss-scale", "--max-rms", "--report", "--export-opencv",
                        "--version", "--help"})
    EXPECT_NE(out.str().find(o), std::string::npos) << o;
  EXPECT_TRUE(log.str().empty());
}

TEST_F(CalibTool, ReportAndExportsAreWrittenBesideCalibJson) {
  const std::string d = copy("outputs");
  const ToolRun r = calibrate(d, d + "/calib.json", {"--report", (d + "/report").c_str(), "--export-opencv", (d + "/export").c_str()});
  ASSERT_EQ(r.code, 0) << r.log;
  const std::string report = io::readFile(d + "/report/report.md");
  EXPECT_NE(report.find("| view | cam1 rms (px) | cam2 rms (px) |"), std::string::npos) << report;
  EXPECT_NE(report.find("held-out"), std::string::npos) << report;
  for (const char* f : {"/report/residuals_cam1.png", "/report/residuals_cam2.png", "/report/overlays/cam1_001.png",
                        "/report/overlays/cam2_001.png", "/export/cam1.yaml", "/export/cam2.yaml", "/export/stereo.yaml",
                        "/export/hand_eye.yaml", "/export/cam1_camera_info.yaml", "/export/cam2_camera_info.yaml"})
    EXPECT_TRUE(fs::exists(d + f)) << f;
}

TEST_F(CalibTool, ShuffledPosesAreRefusedAndNothingIsWritten) {
  // poses.csv's rows rotated by one against the images: the robot's motion no longer explains
  // what the cameras saw (a negative focal length, or tens of pixels of residual).
  for (const int shift : {1, 3}) {
    const std::string d = copy("shuffled" + std::to_string(shift));
    std::vector<io::DatasetPose> poses = io::parsePosesCsv(io::readFile(d + "/poses.csv"), "poses.csv");
    std::vector<io::DatasetPose> moved = poses;
    for (std::size_t i = 0; i < poses.size(); ++i) moved[i].T_b_g = poses[(i + static_cast<std::size_t>(shift)) % poses.size()].T_b_g;
    std::ofstream(d + "/poses.csv") << io::encodePosesCsv(moved);
    const ToolRun r = calibrate(d, d + "/calib.json");
    expectRefused(r, d + "/calib.json", "the calibration is not usable: ");
    EXPECT_NE(r.log.find("do the robot poses of poses.csv belong to the images"), std::string::npos) << r.log;
  }
}

TEST_F(CalibTool, ImagesTooSmallForTheDetectorAreRefusedByName) {
  const std::string d = root_ + "/tiny12";
  {
    io::DatasetWriter w(d, thesisTarget());
    io::PgmImage img;
    img.width = img.height = 12;
    img.pixels.assign(144, 128);
    for (int i = 0; i < 3; ++i) w.add(i, thesisStudyPoses()[static_cast<std::size_t>(i)], img.view(), img.view());
    w.commit();
  }
  expectRefused(calibrate(d, d + "/calib.json"), d + "/calib.json", "cam1/000.pgm: a 12x12 image is too small");
}

TEST_F(CalibTool, BadCommandLinesAreRefused) {
  std::ostringstream log;
  const char* no_out[] = {"vgfc-calibrate", "x"};
  EXPECT_EQ(runCalibrateCommand(2, no_out, log, log), 2);
  const char* bad[] = {"vgfc-calibrate", "x", "-o", "y", "--loss", "l2"};
  EXPECT_EQ(runCalibrateCommand(6, bad, log, log), 2);
  EXPECT_NE(log.str().find("--loss: expected none, huber or cauchy, got 'l2'"), std::string::npos);
  const char* nodir[] = {"vgfc-calibrate", "/nonexistent/ds", "-o", "y"};
  EXPECT_EQ(runCalibrateCommand(4, nodir, log, log), 2);
  EXPECT_NE(log.str().find("/nonexistent/ds: not a dataset directory"), std::string::npos);
  const char* rms[] = {"vgfc-calibrate", "x", "-o", "y", "--max-rms", "-1"};
  EXPECT_EQ(runCalibrateCommand(6, rms, log, log), 2);
  EXPECT_NE(log.str().find("--max-rms: expected a positive number of pixels, got '-1'"), std::string::npos);
  // The old spelling says what replaced it rather than silently dropping the skew it implied.
  const char* old_flag[] = {"vgfc-calibrate", "x", "-o", "y", "--distortion"};
  EXPECT_EQ(runCalibrateCommand(5, old_flag, log, log), 2);
  EXPECT_NE(log.str().find("--distortion: k1, k2 are estimated by default now, and the skew is not: --skew for what"), std::string::npos);
}

}  // namespace
}  // namespace vgfc::calib
