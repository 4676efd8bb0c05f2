// vgfc-calibrate on the real datasets of tests/data (their READMEs give source and licence):
//   - opencv-stereo (OpenCV's stereo samples) with the defaults, in stereo mode and, with cam1
//     alone, in camera mode, against OpenCV's own pipeline on the same images
//     (findChessboardCorners + cornerSubPix over an 11 x 11 window, calibrateCamera k1 k2,
//     stereoCalibrate from those), and the exported OpenCV files read back by cv::FileStorage;
//   - kuka-eye-in-hand (a KUKA arm, camera on the flange) by the half-vs-half check: the
//     calibration fitted on the odd poses predicts the even poses' corners through the robot
//     poses alone, and the reverse; against the closed form (Tsai-Lenz, the method of OpenCV's
//     calibrateHandEye) fitted the same way; the halves' parameters agree within 3 sigma; and on
//     the same images with worse robot poses (random errors added) the chosen model does not
//     lose to the closed form.
// The slow tier: each robot check is two calibrations with their cross-validation, the
// worse-robot one a small statistical study.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <unistd.h>
#include <string>
#include <vector>

#include "base/units.hpp"
#include "calib/model_selection.hpp"
#include "calib/system.hpp"
#include "io/calib_file.hpp"
#include "io/dataset.hpp"
#include "io/file.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"
#include "support/random.hpp"
#include "tools/calibrate/command.hpp"

namespace vgfc::calib {
namespace {

namespace fs = std::filesystem;

const std::string kStereo = "tests/data/opencv-stereo";
const std::string kKuka = "tests/data/kuka-eye-in-hand";

std::string tempDir(const std::string& name) {
  const std::string d = fs::temp_directory_path().string() + "/vgfc-test-calib-real-" + name + "-" + std::to_string(::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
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

Mat3 eig3(const cv::Mat& m) {
  Mat3 out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m.at<double>(r, c);
  return out;
}

const cv::TermCriteria kConverged(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-15);

// OpenCV's pipeline on one camera's images: the sample's detector and calibrateCamera (k1 k2).
struct CvCamera {
  std::vector<std::vector<cv::Point2f>> corners;
  cv::Mat K, dist;
  double rms = 0.0;
};

std::vector<std::vector<cv::Point3f>> objectPoints(std::size_t views) {
  std::vector<cv::Point3f> board;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 9; ++c) board.emplace_back(0.025f * c, 0.025f * r, 0.0f);
  return std::vector<std::vector<cv::Point3f>>(views, board);
}

CvCamera openCvCamera(const std::string& cam) {
  CvCamera out;
  for (const char* n : {"01", "02", "03", "04", "05", "06", "07", "08", "09", "11", "12", "13", "14"}) {
    const cv::Mat img = cv::imread(kStereo + "/" + cam + "/" + n + ".jpg", cv::IMREAD_GRAYSCALE);
    std::vector<cv::Point2f> c;
    EXPECT_TRUE(cv::findChessboardCorners(img, cv::Size(9, 6), c, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) << n;
    cv::cornerSubPix(img, c, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-4));
    out.corners.push_back(c);
  }
  std::vector<cv::Mat> rv, tv;
  out.rms = cv::calibrateCamera(objectPoints(out.corners.size()), out.corners, cv::Size(640, 480), out.K, out.dist, rv, tv,
                                cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST, kConverged);
  return out;
}

void expectIntrinsicsNear(const Camera& ours, const CvCamera& cv, const std::string& what) {
  const Mat3 K = eig3(cv.K);
  EXPECT_NEAR(ours.K(0, 0) / K(0, 0), 1.0, 0.005) << what;
  EXPECT_NEAR(ours.K(1, 1) / K(1, 1), 1.0, 0.005) << what;
  EXPECT_NEAR(ours.K(0, 2), K(0, 2), 3.0) << what;
  EXPECT_NEAR(ours.K(1, 2), K(1, 2), 3.0) << what;
  EXPECT_EQ(ours.K(0, 1), 0.0) << what << ": no skew by default";
  std::printf("%s: fx %.2f (OpenCV %.2f) fy %.2f (%.2f) cx %.2f (%.2f) cy %.2f (%.2f) k1 %.4f (%.4f) k2 %.4f (%.4f)\n",
              what.c_str(), ours.K(0, 0), K(0, 0), ours.K(1, 1), K(1, 1), ours.K(0, 2), K(0, 2), ours.K(1, 2), K(1, 2), ours.k1,
              cv.dist.at<double>(0), ours.k2, cv.dist.at<double>(1));
}

TEST(CalibReal, OpenCvStereoSamplesWithTheDefaultsMatchStereoCalibrate) {
  const std::string dir = tempDir("stereo");
  const ToolRun r = calibrate(kStereo, dir + "/calib.json", {"--export-opencv", (dir + "/export").c_str()});
  ASSERT_EQ(r.code, 0) << r.log;
  const io::CalibrationFile c = io::readCalibration(dir + "/calib.json");
  EXPECT_EQ(c.mode, RigMode::kStereo);
  EXPECT_EQ(c.distortion_model, DistortionModel::kK1K2);
  const CvCamera left = openCvCamera("cam1"), right = openCvCamera("cam2");
  expectIntrinsicsNear(c.rig.cam[0], left, "stereo, camera 1");
  expectIntrinsicsNear(c.rig.cam[1], right, "stereo, camera 2");

  // stereoCalibrate jointly from the per-camera fits, as the sample does.
  cv::Mat K1 = left.K.clone(), D1 = left.dist.clone(), K2 = right.K.clone(), D2 = right.dist.clone(), R, T, E, F;
  const double rms = cv::stereoCalibrate(objectPoints(left.corners.size()), left.corners, right.corners, K1, D1, K2, D2,
                                         cv::Size(640, 480), R, T, E, F,
                                         cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST, kConverged);
  // OpenCV's R, T take camera 1 to camera 2: T_c1_c2^{-1} in vgfc's convention.
  const Pose cv_c2_c1 = makePose(eig3(R), Vec3(T.at<double>(0), T.at<double>(1), T.at<double>(2)));
  const Pose ours_c2_c1 = c.rig.T_c1_c2.inverse();
  const double dt_mm = (ours_c2_c1.translation() - cv_c2_c1.translation()).norm() * 1e3;
  const double dr_deg = rotationAngle(ours_c2_c1.linear().transpose() * cv_c2_c1.linear()) * kDegPerRad;
  EXPECT_LT(dt_mm, 1.5);
  EXPECT_LT(dr_deg, 0.15);
  EXPECT_NEAR(c.rms_px / rms, 1.0, 0.15);
  std::printf("stereo: T_c1_c2 %.2g mm %.2g deg from stereoCalibrate (baseline %.2f mm), rms %.4f px (OpenCV %.4f)\n", dt_mm, dr_deg,
              cv_c2_c1.translation().norm() * 1e3, c.rms_px, rms);

  // The exports: cv::FileStorage reads calib.json's K, distortion and OpenCV's R, T, E, F.
  std::array<cv::Mat, 2> Kx, Dx;
  for (int k = 0; k < 2; ++k) {
    cv::FileStorage f(dir + "/export/cam" + std::to_string(k + 1) + ".yaml", cv::FileStorage::READ);
    ASSERT_TRUE(f.isOpened());
    cv::Mat K, D;
    f["camera_matrix"] >> K;
    f["distortion_coefficients"] >> D;
    EXPECT_LT((eig3(K) - c.rig.cam[k].K).norm(), 1e-9);
    ASSERT_EQ(D.total(), 5u);
    const double want[5] = {c.rig.cam[k].k1, c.rig.cam[k].k2, c.rig.cam[k].p1, c.rig.cam[k].p2, c.rig.cam[k].k3};
    for (int q = 0; q < 5; ++q) EXPECT_NEAR(D.at<double>(q), want[q], 1e-12) << q;
    EXPECT_EQ(static_cast<int>(f["image_width"]), 640);
    EXPECT_EQ(static_cast<int>(f["image_height"]), 480);
    Kx[k] = K, Dx[k] = D;
  }
  cv::FileStorage s(dir + "/export/stereo.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(s.isOpened());
  cv::Mat Rs, Ts, Es, Fs;
  s["R"] >> Rs;
  s["T"] >> Ts;
  s["E"] >> Es;
  s["F"] >> Fs;
  EXPECT_LT((eig3(Rs) - ours_c2_c1.linear()).norm(), 1e-9);
  EXPECT_LT((Vec3(Ts.at<double>(0), Ts.at<double>(1), Ts.at<double>(2)) - ours_c2_c1.translation()).norm(), 1e-12);
  // E and F by their definitions; F in use: each corner of camera 2, undistorted by the exported
  // camera, lies on the epipolar line of its corner in camera 1 (to within the corner noise).
  double worst = 0.0;
  for (std::size_t v = 0; v < left.corners.size(); ++v) {
    std::vector<cv::Point2f> u1, u2;
    cv::undistortPoints(left.corners[v], u1, Kx[0], Dx[0], cv::noArray(), Kx[0]);
    cv::undistortPoints(right.corners[v], u2, Kx[1], Dx[1], cv::noArray(), Kx[1]);
    const Mat3 Fm = eig3(Fs);
    for (std::size_t j = 0; j < u1.size(); ++j) {
      const Vec3 x1(u1[j].x, u1[j].y, 1.0), x2(u2[j].x, u2[j].y, 1.0);
      const Vec3 l = Fm * x1;
      worst = std::max(worst, std::abs(x2.dot(l)) / l.head<2>().norm());  // distance to the epipolar line, px
    }
  }
  EXPECT_LT(worst, 2.0);
  EXPECT_LT((eig3(Es) - skew(ours_c2_c1.translation()) * ours_c2_c1.linear()).norm(), 1e-12);
  std::printf("stereo.yaml: worst distance of a corner to its epipolar line through F %.3f px\n", worst);
  // The ROS camera_info files: YAML (read here by OpenCV's YAML parser, which wants its
  // directive line first) with camera_info's keys and shapes, the same K and distortion.
  for (int k = 0; k < 2; ++k) {
    const std::string name = "cam" + std::to_string(k + 1);
    const std::string text = io::readFile(dir + "/export/" + name + "_camera_info.yaml");
    cv::FileStorage f("%YAML:1.0\n---\n" + text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    ASSERT_TRUE(f.isOpened()) << text;
    EXPECT_EQ(static_cast<std::string>(f["camera_name"]), name);
    EXPECT_EQ(static_cast<int>(f["image_width"]), 640);
    EXPECT_EQ(static_cast<int>(f["image_height"]), 480);
    EXPECT_EQ(static_cast<std::string>(f["distortion_model"]), "plumb_bob");
    auto matrix = [&](const char* key, int rows, int cols) {
      const cv::FileNode n = f[key];
      EXPECT_EQ(static_cast<int>(n["rows"]), rows) << key;
      EXPECT_EQ(static_cast<int>(n["cols"]), cols) << key;
      std::vector<double> data;
      n["data"] >> data;
      EXPECT_EQ(data.size(), static_cast<std::size_t>(rows * cols)) << key;
      return data;
    };
    const std::vector<double> K = matrix("camera_matrix", 3, 3), D = matrix("distortion_coefficients", 1, 5);
    matrix("rectification_matrix", 3, 3);
    matrix("projection_matrix", 3, 4);
    for (int q = 0; q < 9 && K.size() == 9; ++q) EXPECT_NEAR(K[q], c.rig.cam[k].K(q / 3, q % 3), 1e-6 * (1 + std::abs(K[q])));
    if (D.size() == 5) {
      EXPECT_NEAR(D[0], c.rig.cam[k].k1, 1e-9);
    }
  }
  fs::remove_all(dir);
}

// The thesis' pinhole on these barrel-distorted lenses: the tool says what is missing.
TEST(CalibReal, WithoutDistortionTheToolSaysTheResidualsShowIt) {
  const std::string dir = tempDir("nodist");
  const ToolRun r = calibrate(kStereo, dir + "/calib.json", {"--no-distortion"});
  ASSERT_EQ(r.code, 0) << r.log;
  for (const char* cam : {"camera 1", "camera 2"})
    EXPECT_NE(r.log.find(std::string(cam) + ": the residuals show unmodelled distortion (a radial pattern): --distortion-model k1k2"),
              std::string::npos)
        << r.log;
  std::printf("--no-distortion: rms %.3f px\n", io::readCalibration(dir + "/calib.json").rms_px);
  const ToolRun d = calibrate(kStereo, dir + "/calib.json");
  EXPECT_EQ(d.log.find("unmodelled distortion"), std::string::npos) << d.log;
  EXPECT_EQ(d.log.find("unmodelled skew"), std::string::npos) << d.log;  // a real camera's pixels are square
  fs::remove_all(dir);
}

// --detector sb on real images (pairs 01-06: the sector-based detector costs 0.5 s of CPU an
// image): it finds at least the boards OpenCV's findChessboardCornersSB finds with flags 0 (its
// CALIB_CB_NORMALIZE_IMAGE misses most), skips the others by name, and calibrates within the
// bounds of the defaults against OpenCV's pipeline on all 13 pairs.
TEST(CalibReal, TheSectorBasedDetectorFindsWhatOpenCvsFindsAndCalibrates) {
  const std::string dir = tempDir("sb");
  std::array<int, 2> expected{0, 0};
  for (int k = 0; k < 2; ++k) {
    const std::string cam = "/cam" + std::to_string(k + 1);
    fs::create_directories(dir + "/ds" + cam);
    for (const char* n : {"01", "02", "03", "04", "05", "06"}) {
      const std::string src = kStereo + cam + "/" + n + ".jpg";
      fs::copy_file(src, dir + "/ds" + cam + "/" + n + ".jpg");
      std::vector<cv::Point2f> c;
      expected[k] += cv::findChessboardCornersSB(cv::imread(src, cv::IMREAD_GRAYSCALE), cv::Size(9, 6), c, 0) ? 1 : 0;
    }
  }
  fs::copy_file(kStereo + "/target.json", dir + "/ds/target.json");
  const ToolRun r = calibrate(dir + "/ds", dir + "/calib.json", {"--detector", "sb"});
  ASSERT_EQ(r.code, 0) << r.log;
  const std::size_t at = r.log.find("target found in ");
  ASSERT_NE(at, std::string::npos) << r.log;
  int found[2] = {0, 0};
  ASSERT_EQ(std::sscanf(r.log.c_str() + at, "target found in %d of 6 images of cam1 and %d of 6", &found[0], &found[1]), 2) << r.log;
  for (int k = 0; k < 2; ++k) EXPECT_GE(found[k], expected[k]) << r.log;
  const io::CalibrationFile c = io::readCalibration(dir + "/calib.json");
  const CvCamera left = openCvCamera("cam1"), right = openCvCamera("cam2");
  expectIntrinsicsNear(c.rig.cam[0], left, "--detector sb, camera 1");
  expectIntrinsicsNear(c.rig.cam[1], right, "--detector sb, camera 2");
  std::printf("--detector sb on pairs 01-06: found %d and %d of 6 (OpenCV's SB with flags 0: %d and %d), rms %.3f px\n", found[0],
              found[1], expected[0], expected[1], c.rms_px);
  fs::remove_all(dir);
}

TEST(CalibReal, OneCameraAloneIsTheCameraMode) {
  const std::string dir = tempDir("camera");
  fs::create_directories(dir + "/ds");
  fs::copy(kStereo + "/cam1", dir + "/ds/cam1", fs::copy_options::recursive);
  fs::copy_file(kStereo + "/target.json", dir + "/ds/target.json");
  const ToolRun r = calibrate(dir + "/ds", dir + "/calib.json");
  ASSERT_EQ(r.code, 0) << r.log;
  const io::CalibrationFile c = io::readCalibration(dir + "/calib.json");
  EXPECT_EQ(c.mode, RigMode::kCamera);
  EXPECT_EQ(c.cameras, 1);
  const CvCamera left = openCvCamera("cam1");
  expectIntrinsicsNear(c.rig.cam[0], left, "camera mode");
  EXPECT_NEAR(c.rms_px / left.rms, 1.0, 0.15) << "OpenCV " << left.rms;
  std::printf("camera mode: rms %.4f px (OpenCV calibrateCamera %.4f)\n", c.rms_px, left.rms);
  fs::remove_all(dir);
}

// The KUKA dataset's corners, detected once for the robot tests.
const Detections& kukaCorners() {
  static const Detections d = [] {
    std::ostringstream log;
    return detectDataset(io::readDataset(kKuka), ChessboardOptions{}, log);
  }();
  return d;
}

HalvesCheck halves(const SystemObservations& obs, RobotErrorModel m) {
  SystemOptions o;
  o.robot_error = m;
  return checkHalves(obs, o);
}

TEST(CalibReal, EyeInHandOnTheKukaArmPredictsTheOtherHalfBetterThanTsaiWithHonestSigmas) {
  const Detections& det = kukaCorners();
  ASSERT_EQ(det.obs.views(), 28);
  ASSERT_EQ(det.obs.mode, RigMode::kEyeInHand);
  const HalvesCheck chosen = halves(det.obs, RobotErrorModel::kAuto);
  const HalvesCheck tsai = halves(det.obs, RobotErrorModel::kClosedForm);
  const HalvesCheck exact = halves(det.obs, RobotErrorModel::kExact);
  std::printf("kuka eye-in-hand, odd vs even: chosen (%s, %s) %.3f px, closed form (Tsai-Lenz) %.3f px, exact poses (2.8) %.3f px\n",
              toString(chosen.half[0].robot_error), toString(chosen.half[1].robot_error), chosen.holdout_rms_px,
              tsai.holdout_rms_px, exact.holdout_rms_px);
  EXPECT_LE(chosen.holdout_rms_px, 1.1);
  EXPECT_LT(chosen.holdout_rms_px, tsai.holdout_rms_px);
  const int w = chosen.worst();
  std::printf("  largest half-vs-half disagreement %.2f sigma (%s); exact poses: %.2f sigma (%s)\n", chosen.z(w),
              chosen.names[w].c_str(), exact.z(exact.worst()), exact.names[exact.worst()].c_str());
  EXPECT_LE(chosen.z(w), 3.0) << chosen.names[w];
  EXPECT_LE(exact.z(exact.worst()), 3.0) << exact.names[exact.worst()];
  for (int j = 0; j < chosen.z.size(); ++j) EXPECT_GT(chosen.z(j) + exact.z(j), 0.0) << chosen.names[j] << " has no sigma";
}

// The tool with its defaults on the KUKA arm writes a calib.json that the firmware's reader
// takes (the lens, k1 -0.12 and k2 0.06 on a 1920 x 1200 image, is invertible over the image),
// and finds no skew.
TEST(CalibReal, TheToolCalibratesTheKukaArmWithItsDefaults) {
  const std::string dir = tempDir("kuka");
  const ToolRun r = calibrate(kKuka, dir + "/calib.json");
  ASSERT_EQ(r.code, 0) << r.log;
  const io::CalibrationFile c = io::readCalibration(dir + "/calib.json");
  EXPECT_EQ(c.mode, RigMode::kEyeInHand);
  EXPECT_LT(c.rms_px, 1.0);
  EXPECT_EQ(r.log.find("unmodelled"), std::string::npos) << r.log;
  std::printf("kuka, the tool's defaults: rms %.3f px, held-out %.3f px (%s)\n", c.rms_px, c.holdout_rms_px, toString(c.robot_error));
  fs::remove_all(dir);
}

// The same images with robot poses worse than the KUKA's: each reported flange pose turned
// and moved by a random error (per axis sigma_deg, sigma_mm). The cross-validation must then
// not prefer a model that loses to the closed form on unseen poses. The closed form's sigmas
// are the spread of 8 fold fits alone (7 degrees of freedom), so the halves' z follows
// Student's t with 7 degrees of freedom rather than a normal: the bound is t_7's 0.999
// quantile, 4.8, a family-wise level under 5 % over the 18 parameters.
TEST(CalibReal, OnWorseRobotPosesTheChosenModelDoesNotLoseToTheClosedForm) {
  struct Level {
    double deg, mm;
    unsigned seed;
  };
  for (const Level l : {Level{0.05, 0.5, 1}, Level{0.2, 2.0, 2}}) {
    SystemObservations obs = kukaCorners().obs;
    test::Rng rng(l.seed);
    for (Pose& p : obs.T_b_g) {
      const Vec3 w(rng.normal(), rng.normal(), rng.normal()), t(rng.normal(), rng.normal(), rng.normal());
      p = p * makePose(rotationFromAngleAxis(w * l.deg * kRadPerDeg), t * l.mm * 1e-3);
    }
    const HalvesCheck chosen = halves(obs, RobotErrorModel::kAuto);
    const HalvesCheck tsai = halves(obs, RobotErrorModel::kClosedForm);
    std::printf("kuka + %.2f deg / %.1f mm per axis (seed %u): chosen (%s, %s) %.3f px, closed form %.3f px; largest z %.2f (%s)\n",
                l.deg, l.mm, l.seed, toString(chosen.half[0].robot_error), toString(chosen.half[1].robot_error),
                chosen.holdout_rms_px, tsai.holdout_rms_px, chosen.z(chosen.worst()), chosen.names[chosen.worst()].c_str());
    EXPECT_LE(chosen.holdout_rms_px, 1.02 * tsai.holdout_rms_px) << l.deg << " deg";
    EXPECT_LE(chosen.z(chosen.worst()), 4.8) << chosen.names[chosen.worst()];
  }
}

}  // namespace
}  // namespace vgfc::calib
