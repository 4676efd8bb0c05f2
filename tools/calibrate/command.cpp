#include "tools/calibrate/command.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "base/version.hpp"

#include "calib/chessboard.hpp"
#include "calib/diagnostics.hpp"
#include "calib/half_turns.hpp"
#include "calib/model_selection.hpp"
#include "calib/system.hpp"
#include "io/calib_file.hpp"
#include "io/dataset.hpp"
#include "io/error.hpp"
#include "tools/calibrate/export.hpp"
#include "tools/calibrate/images.hpp"
#include "tools/calibrate/report.hpp"

namespace vgfc::calib {

namespace {

const char* const kUsage = "usage: vgfc-calibrate DATASET -o calib.json [options]   (--help lists them)\n";

const char* const kHelp =
    "usage: vgfc-calibrate DATASET -o calib.json [options]\n"
    "\n"
    "Calibrates cameras (and a robot) from images of a chessboard (docs/calibration.md). The\n"
    "dataset's files choose the mode: DATASET/target.json and cam1/ (one camera); with cam2/\n"
    "(stereo, views paired by number); with poses.csv (robot: target.json's \"mount\" gripper =\n"
    "cameras fixed, eye-to-hand; world = cameras on the gripper, eye-in-hand). Images N.pgm,\n"
    "N.png or N.jpg.\n"
    "\n"
    "  -o FILE                   the calibration, calib.json (nothing is written on failure)\n"
    "  --detector auto|classic|sb   chessboard corners: classic findChessboardCorners +\n"
    "                            cornerSubPix, sb findChessboardCornersSB, auto classic then sb\n"
    "                            where it finds no board (default auto)\n"
    "  --distortion-model k1k2|k1k2k3|plumb_bob   lens distortion (default k1k2; plumb_bob is\n"
    "                            OpenCV's k1 k2 p1 p2 k3)\n"
    "  --no-distortion           the pinhole without distortion (the thesis' model)\n"
    "  --skew                    estimate the skew of K (default 0, as OpenCV and ROS; a\n"
    "                            warning says when the residuals show a sheared pixel grid)\n"
    "  --robot-error auto|closed_form|images|exact|first_order   how the robot's pose errors\n"
    "                            are treated (robot datasets; default auto: the one that predicts\n"
    "                            left-out views best, by k-fold cross-validation)\n"
    "  --folds K                 the k of the cross-validation (default 8; 0: none)\n"
    "  --fit-target-scale        robot datasets: estimate the board's scale from the robot's\n"
    "                            translations (a board printed at the wrong size)\n"
    "  --check-halves            robot datasets: also calibrate on the odd and on the even poses,\n"
    "                            predict each other's corners through the robot poses, and\n"
    "                            compare the halves' parameters in units of their sigmas\n"
    "  --loss none|huber|cauchy  robust loss for wrong corners (default none)\n"
    "  --loss-scale PX           its scale (default 1 px)\n"
    "  --max-rms PX              refuse a calibration whose reprojection RMS is above PX (default\n"
    "                            2 px: the poses or the images do not belong together)\n"
    "  --report DIR              per-view RMS, residual plots, corner overlays, held-out figures\n"
    "  --export-opencv DIR       OpenCV FileStorage YAML (cam1.yaml, cam2.yaml, stereo.yaml,\n"
    "                            hand_eye.yaml) and ROS camera_info YAML (cam1_camera_info.yaml)\n"
    "  --version                 the version and exit\n"
    "  -h, --help                this list\n"
    "\n"
    "Exit 0 done, 2 bad command line or input, or a calibration that is not usable (the message\n"
    "says why; no calib.json).\n";

struct Args {
  std::string dataset, output, report, export_dir;
  bool help = false, check_halves = false;
  double max_rms_px = 2.0;  // a larger reprojection error means the poses do not explain the images
  ChessboardOptions chess;
  SystemOptions system;
};

bool parseArgs(int argc, const char* const* argv, Args* a, std::string* why) {
  bool no_distortion = false, model_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        *why = std::string(name) + " needs a value";
        return nullptr;
      }
      return argv[++i];
    };
    if (s == "-h" || s == "--help") {
      a->help = true;
    } else if (s == "-o" || s == "--report" || s == "--export-opencv") {
      const char* v = value(s.c_str());
      if (!v) return false;
      (s == "-o" ? a->output : s == "--report" ? a->report : a->export_dir) = v;
    } else if (s == "--detector") {
      const char* v = value("--detector");
      if (!v) return false;
      if (!fromString(v, &a->chess.detector))
        return *why = std::string("--detector: expected auto, classic or sb, got '") + v + "'", false;
    } else if (s == "--distortion-model") {
      const char* v = value("--distortion-model");
      if (!v) return false;
      if (!fromString(v, &a->system.camera.distortion) || a->system.camera.distortion == DistortionModel::kNone)
        return *why = std::string("--distortion-model: expected k1k2, k1k2k3 or plumb_bob, got '") + v + "'", false;
      model_given = true;
    } else if (s == "--no-distortion") {
      no_distortion = true;
    } else if (s == "--distortion") {
      // Before k1, k2 were the default, --distortion added them to the thesis' K (with skew).
      // Accepting it silently would now drop the skew those command lines had.
      return *why = "--distortion: k1, k2 are estimated by default now, and the skew is not: --skew for what "
                    "--distortion did (the thesis' K with k1, k2), nothing for k1, k2 without skew", false;
    } else if (s == "--skew") {
      a->system.camera.skew = true;
    } else if (s == "--robot-error") {
      const char* v = value("--robot-error");
      if (!v) return false;
      if (!fromString(v, &a->system.robot_error))
        return *why = std::string("--robot-error: expected auto, closed_form, images, exact or first_order, got '") + v + "'", false;
    } else if (s == "--folds") {
      const char* v = value("--folds");
      if (!v) return false;
      char* end = nullptr;
      const long k = std::strtol(v, &end, 10);
      if (*end != '\0' || k < 0 || k == 1 || k > 100)
        return *why = std::string("--folds: expected 0 (none) or 2..100, got '") + v + "'", false;
      a->system.folds = static_cast<int>(k);
    } else if (s == "--check-halves") {
      a->check_halves = true;
    } else if (s == "--fit-target-scale") {
      a->system.target_scale = true;
    } else if (s == "--loss") {
      const char* v = value("--loss");
      if (!v) return false;
      if (std::strcmp(v, "none") == 0) a->system.loss = RobustLoss::kNone;
      else if (std::strcmp(v, "huber") == 0) a->system.loss = RobustLoss::kHuber;
      else if (std::strcmp(v, "cauchy") == 0) a->system.loss = RobustLoss::kCauchy;
      else return *why = std::string("--loss: expected none, huber or cauchy, got '") + v + "'", false;
    } else if (s == "--loss-scale") {
      const char* v = value("--loss-scale");
      if (!v) return false;
      char* end = nullptr;
      a->system.loss_scale_px = std::strtod(v, &end);
      if (*end != '\0' || !(a->system.loss_scale_px > 0) || !std::isfinite(a->system.loss_scale_px))
        return *why = std::string("--loss-scale: expected a positive number of pixels, got '") + v + "'", false;
    } else if (s == "--max-rms") {
      const char* v = value("--max-rms");
      if (!v) return false;
      char* end = nullptr;
      a->max_rms_px = std::strtod(v, &end);
      if (*end != '\0' || !(a->max_rms_px > 0) || !std::isfinite(a->max_rms_px))
        return *why = std::string("--max-rms: expected a positive number of pixels, got '") + v + "'", false;
    } else if (!s.empty() && s[0] == '-') {
      return *why = "unknown option '" + s + "'", false;
    } else if (a->dataset.empty()) {
      a->dataset = s;
    } else {
      return *why = "unexpected argument '" + s + "'", false;
    }
  }
  if (a->help) return true;
  if (no_distortion && model_given) return *why = "--no-distortion and --distortion-model exclude each other", false;
  if (no_distortion) a->system.camera.distortion = DistortionModel::kNone;
  if (a->dataset.empty()) return *why = "no DATASET given", false;
  if (a->output.empty()) return *why = "no output file given (-o calib.json)", false;
  return true;
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

std::string fmt(const char* f, double a, double b = 0.0) {
  char buf[128];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

}  // namespace

Detections detectDataset(const io::Dataset& d, const ChessboardOptions& chess, std::ostream& log) {
  Detections out;
  SystemObservations& obs = out.obs;
  obs.mode = d.mode;
  obs.cameras = d.cameras;
  obs.model = modelPoints(d.target);
  for (const io::DatasetView& v : d.views) {
    std::array<ViewCorners, 2> found;
    for (int k = 0; k < d.cameras; ++k) {
      if (v.image[k].empty()) continue;
      ++out.images_per_camera[k];
      const std::string name = d.dir + "/" + v.image[k];
      const io::PgmImage img = readGrayImage(name);
      io::checkCalibrationImageSize(img, name);
      if (obs.width == 0) obs.width = img.width, obs.height = img.height;
      if (img.width != obs.width || img.height != obs.height)
        throw io::IoError(name + ": image is " + std::to_string(img.width) + "x" + std::to_string(img.height) + ", the others " +
                          std::to_string(obs.width) + "x" + std::to_string(obs.height));
      Chessboard cb;
      try {
        cb = detectChessboard(img.view(), d.target, chess);
      } catch (const CalibError& e) {
        throw io::IoError(name + ": " + e.what());
      }
      if (!cb.found) {
        log << "vgfc-calibrate: " << name << ": target not found, skipped\n";
        continue;
      }
      out.ambiguous = out.ambiguous || cb.ambiguous;
      found[k] = cb.corners;
      ++out.found[k];
    }
    if (found[0].empty() && found[1].empty()) continue;
    out.numbers.push_back(v.index);
    out.images.push_back(v.image);
    if (hasRobot(d.mode)) obs.T_b_g.push_back(v.T_b_g);
    for (int k = 0; k < d.cameras; ++k) obs.corners[k].push_back(found[k]);
  }
  return out;
}

namespace {

// Exit 2 reasons before the calibration: too few images with the target, by camera.
std::string tooFewDetections(const Detections& det, const io::Dataset& d, const ChessboardOptions& chess) {
  if (det.found[0] + det.found[1] == 0) return "the target was not found in any image of " + d.dir;
  const int need = hasRobot(d.mode) ? 3 : 3;
  for (int k = 0; k < d.cameras; ++k) {
    const std::string cam = "cam" + std::to_string(k + 1);
    if (det.found[k] < need)
      return cam + ": the target was found in " + std::to_string(det.found[k]) + " of " + std::to_string(det.images_per_camera[k]) +
             " images, need at least " + std::to_string(need) + (hasRobot(d.mode) ? " poses" : " views");
    if (2 * det.found[k] < det.images_per_camera[k])
      return cam + ": the " + std::string(toString(chess.detector)) + " detector found the target in only " +
             std::to_string(det.found[k]) + " of " + std::to_string(det.images_per_camera[k]) +
             " images (fewer than half): check target.json's inner_corners (" + std::to_string(d.target.cols) + " x " +
             std::to_string(d.target.rows) + " inner corners, not squares) or try another --detector";
  }
  if (d.mode == RigMode::kStereo) {
    int both = 0;
    for (int i = 0; i < det.obs.views(); ++i) both += det.obs.seen(0, i) && det.obs.seen(1, i) ? 1 : 0;
    if (both < 3) return "stereo: the target was found by both cameras in " + std::to_string(both) + " views, need at least 3";
    if (det.ambiguous)
      return "stereo: a " + std::to_string(d.target.cols) + " x " + std::to_string(d.target.rows) +
             " board looks the same turned by a half turn, so the two cameras' corner orders cannot be matched without a "
             "robot: use a board with cols + rows odd (e.g. 9 x 6)";
  }
  return "";
}

}  // namespace

int runCalibrateCommand(int argc, const char* const* argv, std::ostream& out, std::ostream& log) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--version") == 0) {
      out << "vgfc-calibrate " << version() << " (" << architecture() << ")\n";
      return 0;
    }
  Args args;
  std::string why;
  if (!parseArgs(argc, argv, &args, &why)) {
    log << "vgfc-calibrate: " << why << "\n" << kUsage;
    return 2;
  }
  if (args.help) {
    out << kHelp;
    return 0;
  }
  const auto start = std::chrono::steady_clock::now();
  try {
    const io::Dataset d = io::readDataset(args.dataset);
    log << "vgfc-calibrate: mode " << toString(d.mode) << ", " << d.cameras << (d.cameras == 1 ? " camera, " : " cameras, ")
        << d.views.size() << " views, target " << d.target.cols << "x" << d.target.rows << " inner corners of "
        << d.target.square_m * 1e3 << " mm\n";
    if (args.check_halves && !hasRobot(d.mode)) {
      log << "vgfc-calibrate: --check-halves needs a robot dataset (poses.csv); " << args.dataset << " is a " << toString(d.mode)
          << " dataset\n";
      return 2;
    }
    Detections det = detectDataset(d, args.chess, log);
    log << "vgfc-calibrate: target found in " << det.found[0] << " of " << det.images_per_camera[0] << " images of cam1";
    if (d.cameras == 2) log << " and " << det.found[1] << " of " << det.images_per_camera[1] << " of cam2";
    log << " (" << fmt("%.1f", seconds(start)) << " s)\n";
    const std::string few = tooFewDetections(det, d, args.chess);
    if (!few.empty()) {
      log << "vgfc-calibrate: " << few << "\n";
      return 2;
    }
    if (det.ambiguous) resolveHalfTurns(&det.obs, d.target);
    const auto fit_start = std::chrono::steady_clock::now();
    log << "vgfc-calibrate: " << (hasRobot(d.mode) ? "steps 1-3 (Zhang, Tsai-Lenz, joint optimisation (2.8))" : "Zhang and the joint fit")
        << ", distortion " << toString(args.system.camera.distortion) << "\n";
    const CalibrationRun run = calibrateSystem(det.obs, args.system);
    const SystemCalibration& cal = run.final;
    // A result the firmware would refuse, or one whose images the model does not explain
    // (poses.csv out of step with the images, a moved camera), is not written.
    io::CalibrationFile file = io::calibrationFile(det.obs, cal, args.system.camera, det.numbers);
    std::string bad = implausibleResult(det.obs, cal);
    if (bad.empty()) bad = io::calibrationProblem(file);
    if (bad.empty() && !(cal.rms_px <= args.max_rms_px))
      bad = "rms " + fmt("%g", cal.rms_px) + " px is above --max-rms " + fmt("%g", args.max_rms_px) + " px";
    if (!bad.empty()) {
      log << "vgfc-calibrate: " << args.dataset << ": the calibration is not usable: " << bad << " (rms " << fmt("%g", cal.rms_px)
          << " px over " << cal.corners << " corners); "
          << (hasRobot(d.mode) ? "do the robot poses of poses.csv belong to the images beside them? " : "") << args.output
          << " not written\n";
      return 2;
    }
    std::vector<std::string> notes;
    const std::vector<ModelTest> tests = unmodelledDistortion(det.obs, run, args.system.camera);
    for (const ModelTest& t : tests)
      if (t.significant())
        notes.push_back("camera " + std::to_string(t.camera + 1) + ": the residuals show unmodelled distortion (a radial pattern): " +
                        "--distortion-model " + toString(t.next.distortion) +
                        " would lower its image fit from " + fmt("%.3f px to %.3f px", t.rms_px, t.next_rms_px));
    const ModelTest skew = unmodelledSkew(det.obs, cal, args.system);
    if (skew.significant())
      notes.push_back("the residuals show an unmodelled skew (a sheared pixel grid): --skew would lower the rms from " +
                      fmt("%.3f px to %.3f px", skew.rms_px, skew.next_rms_px) +
                      "; with the skew held at 0 the principal points and the transforms take up the shear");
    if (args.system.camera.skew && !args.export_dir.empty())
      notes.push_back("the skew of K is estimated, but OpenCV's and ROS's camera models have none: the exported files drop it");
    if (hasRobot(d.mode) && cal.robot_error == RobotErrorModel::kFirstOrder)
      notes.push_back("the robot's poses were corrected by the first-order error model in calib.json's robot_error; the "
                      "transforms hold for corrected poses (docs/calibration.md)");
    for (const std::string& n : notes) log << "vgfc-calibrate: warning: " << n << "\n";
    if (args.check_halves) {
      const HalvesCheck h = checkHalves(det.obs, args.system);
      const int w = h.worst();
      notes.push_back(std::string("half-vs-half: fitted on the odd poses and on the even ones (robot error models ") +
                      toString(h.half[0].robot_error) + ", " + toString(h.half[1].robot_error) +
                      "), each half predicts the other's corners with " + fmt("%.3f px RMS", h.holdout_rms_px) +
                      "; the halves' largest disagreement is " + fmt("%.2f sigma", h.z(w)) + " (" + h.names[w] + ")");
      log << "vgfc-calibrate: " << notes.back() << "\n";
    }
    if (!args.report.empty()) {
      ReportInput in;
      in.dataset = &d;
      in.obs = &det.obs;
      in.cal = &cal;
      in.model = args.system.camera;
      in.view_numbers = det.numbers;
      in.images = det.images;
      in.distortion = tests;
      in.skew = skew;
      in.notes = notes;
      writeReport(args.report, in);
    }
    if (!args.export_dir.empty()) exportCalibration(args.export_dir, file);
    io::writeCalibration(args.output, file);
    log << "vgfc-calibrate: rms " << fmt("%.3f", cal.rms_px) << " px over " << cal.corners << " corners";
    if (cal.holdout_rms_px >= 0)
      log << ", held-out " << fmt("%.3f", cal.holdout_rms_px) << " px (" << cal.folds << "-fold, robot error model "
          << toString(cal.robot_error) << ")";
    log << "; detection " << fmt("%.1f", std::chrono::duration<double>(fit_start - start).count()) << " s, calibration "
        << fmt("%.1f", seconds(fit_start)) << " s; wrote " << args.output << "\n";
    return 0;
  } catch (const io::IoError& e) {
    log << "vgfc-calibrate: " << e.what() << "\n";
  } catch (const CalibError& e) {
    log << "vgfc-calibrate: " << args.dataset << ": " << e.what() << "\n";
  }
  return 2;
}

}  // namespace vgfc::calib
