#include "tools/calibrate/command.hpp"

#include <cmath>
#include <cstring>
#include <iostream>
#include <string>

#include "base/version.hpp"

#include "calib/chessboard.hpp"
#include "calib/half_turns.hpp"
#include "calib/system.hpp"
#include "io/calib_file.hpp"
#include "io/dataset.hpp"
#include "io/error.hpp"

namespace vgfc::calib {

namespace {

const char* const kUsage =
    "usage: vgfc-calibrate DATASET -o calib.json [--detector sb|classic] [--distortion]\n"
    "                      [--loss none|huber|cauchy] [--loss-scale PX] [--max-rms PX]\n";

const char* const kHelp =
    "Usage: vgfc-calibrate DATASET -o calib.json [OPTION]...\n"
    "Calibrates the cell's stereo rig (K1, K2, T_c1_b, T_c1_c2) and the target on the gripper\n"
    "(T_t_g) from a calibration dataset: target.json, poses.csv and the two cameras' images, as the\n"
    "firmware's calibrate mission writes it (docs/calibration.md). calib.json is written atomically.\n"
    "\n"
    "Options:\n"
    "  -o FILE                 write the calibration to FILE (required)\n"
    "  --detector KIND         classic (the default: findChessboardCorners + cornerSubPix, falling\n"
    "                          back to the sector-based detector) or sb (findChessboardCornersSB)\n"
    "  --distortion            also estimate the radial distortion k1, k2 of both cameras\n"
    "  --loss KIND             none (the default), huber or cauchy: a robust loss on the corners\n"
    "  --loss-scale PX         the robust loss's scale in pixels (default 1)\n"
    "  --version               print the version and exit\n"
    "  --help                  print this help and exit\n"
    "\n"
    "Exit status:\n"
    "  0   calib.json written\n"
    "  2   a bad command line, a missing or corrupt file, no target found, too few views or poses\n"
    "      that leave the rig unobservable; nothing is written\n";

struct Args {
  std::string dataset, output;
  double max_rms_px = 2.0;  // a larger reprojection error means the poses do not explain the images
  ChessboardOptions chess;
  SystemOptions system;
};

bool parseArgs(int argc, const char* const* argv, Args* a, std::string* why) {
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        *why = std::string(name) + " needs a value";
        return nullptr;
      }
      return argv[++i];
    };
    if (s == "-o") {
      const char* v = value("-o");
      if (!v) return false;
      a->output = v;
    } else if (s == "--detector") {
      const char* v = value("--detector");
      if (!v) return false;
      if (std::strcmp(v, "sb") == 0) a->chess.detector = CornerDetector::kSectorBased;
      else if (std::strcmp(v, "classic") == 0) a->chess.detector = CornerDetector::kClassicSubPix;
      else return *why = std::string("--detector: expected sb or classic, got '") + v + "'", false;
    } else if (s == "--distortion") {
      a->system.distortion = true;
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
  if (a->dataset.empty()) return *why = "no DATASET given", false;
  if (a->output.empty()) return *why = "no output file given (-o calib.json)", false;
  return true;
}

}  // namespace

int runCalibrateCommand(int argc, const char* const* argv, std::ostream& log) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::cout << kHelp;
      return 0;
    }
    if (std::strcmp(argv[i], "--version") == 0) {
      std::cout << "vgfc-calibrate " << version() << " (" << architecture() << ")\n";
      return 0;
    }
  }
  Args args;
  std::string why;
  if (!parseArgs(argc, argv, &args, &why)) {
    log << "vgfc-calibrate: " << why << "\n" << kUsage;
    return 2;
  }
  try {
    const io::Dataset d = io::readDataset(args.dataset);
    log << "vgfc-calibrate: " << d.poses.size() << " poses, target " << d.target.cols << "x" << d.target.rows
        << " inner corners of " << d.target.square_m * 1e3 << " mm\n";
    SystemObservations obs;
    obs.model = modelPoints(d.target);
    std::vector<int> indices;
    bool ambiguous = false;
    std::array<std::vector<ViewCorners>, 2> corners;
    std::vector<Pose> robot;
    for (const io::DatasetPose& p : d.poses) {
      ViewCorners found[2];
      for (int k = 0; k < 2; ++k) {
        const std::string name = args.dataset + "/" + io::datasetImageName(k, p.index);
        const io::PgmImage img = io::readDatasetImage(d, k, p.index);
        if (obs.width == 0) obs.width = img.width, obs.height = img.height;
        if (img.width != obs.width || img.height != obs.height)
          throw io::IoError(name + ": image is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                            ", the others " + std::to_string(obs.width) + "x" + std::to_string(obs.height));
        const Chessboard cb = detectChessboard(img.view(), d.target, args.chess);
        if (!cb.found) {
          log << "vgfc-calibrate: " << name << ": target not found, skipped\n";
          continue;
        }
        ambiguous = ambiguous || cb.ambiguous;
        found[k] = cb.corners;
      }
      if (found[0].empty() && found[1].empty()) continue;
      indices.push_back(p.index);
      robot.push_back(p.T_b_g);
      for (int k = 0; k < 2; ++k) corners[k].push_back(found[k]);
    }
    obs.T_b_g = robot;
    obs.corners = corners;
    int seen[2] = {0, 0};
    for (int k = 0; k < 2; ++k)
      for (const ViewCorners& v : corners[k]) seen[k] += v.empty() ? 0 : 1;
    log << "vgfc-calibrate: target found in " << seen[0] << " images of camera 1 and " << seen[1]
        << " of camera 2\n";
    if (seen[0] == 0 && seen[1] == 0) {
      log << "vgfc-calibrate: the target was not found in any image of " << args.dataset << "\n";
      return 2;
    }
    if (ambiguous) resolveHalfTurns(&obs, d.target);
    log << "vgfc-calibrate: steps 1-3 (Zhang, Tsai-Lenz, joint optimisation)\n";
    const CalibrationRun run = calibrateSystem(obs, args.system);
    io::CalibrationFile out;
    out.rig.cam[0] = run.final.params.cam[0];
    out.rig.cam[1] = run.final.params.cam[1];
    out.rig.T_c1_b = run.final.params.T_c1_b;
    out.rig.T_c1_c2 = run.final.params.T_c1_c2;
    out.rig.width = obs.width;
    out.rig.height = obs.height;
    out.T_t_g = run.final.params.T_t_g;
    out.rms_px = run.final.rms_px;
    out.poses_used = indices;
    out.sigma = run.final.sigma;
    // A result the firmware would refuse, or one whose images the robot's poses do not explain
    // (poses.csv out of step with the images, a moved camera), is not written.
    const std::string problem = io::calibrationProblem(out);
    if (!problem.empty() || !(out.rms_px <= args.max_rms_px)) {
      log << "vgfc-calibrate: " << args.dataset << ": the calibration is not usable: ";
      if (!problem.empty()) log << problem;
      else log << "rms " << out.rms_px << " px is above --max-rms " << args.max_rms_px << " px";
      log << " (rms " << out.rms_px << " px over " << run.final.corners
          << " corners); do the robot poses of poses.csv belong to the images beside them? " << args.output
          << " not written\n";
      return 2;
    }
    io::writeCalibration(args.output, out);
    log << "vgfc-calibrate: rms " << run.final.rms_px << " px over " << run.final.corners << " corners; wrote "
        << args.output << "\n";
    return 0;
  } catch (const io::IoError& e) {
    log << "vgfc-calibrate: " << e.what() << "\n";
  } catch (const CalibError& e) {
    log << "vgfc-calibrate: " << args.dataset << ": " << e.what() << "\n";
  }
  return 2;
}

}  // namespace vgfc::calib
