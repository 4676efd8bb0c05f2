// vgfc-calib-study [--out DIR] [--runs N] [--max-sigma PX] [--levels N] [--seed S]
//
// The error analysis of thesis section 3.1 on "virtual images" (3.1)-(3.2) of the thesis rig
// (src/calib/thesis_rig.hpp): for noise sigma from 0 to --max-sigma px in --levels steps,
// --runs calibrations per level; the absolute error of every parameter before (steps 1-2) and
// after (step 3) the final optimisation goes to DIR/study.csv, which
// tools/calib-study/plot.py turns into Figures 3.1-3.5. Then the analogue of Tables 3.1-3.4
// (images 1-8, odd, even at sigma = 0.1 px, one seed) goes to DIR/tables.md.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>

#include "base/guarded_main.hpp"
#include "base/units.hpp"
#include "calib/system.hpp"
#include "calib/thesis_rig.hpp"
#include "io/error.hpp"
#include "io/file.hpp"
#include "math/rotation.hpp"

namespace {

using namespace vgfc;
using namespace vgfc::calib;

// The parameters of the figures: intrinsics (Figures 3.1, 3.2), then t and Euler angles of
// T_c1_c2 (3.3), T_c1_b (3.4), T_t_g (3.5; the thesis plots T_g^t, our T_t_g).
std::vector<double> figureParameters(const SystemParameters& p) {
  std::vector<double> v;
  for (int k = 0; k < 2; ++k) {
    const Mat3& K = p.cam[k].K;
    for (double x : {K(0, 0), K(1, 1), K(0, 1), K(0, 2), K(1, 2)}) v.push_back(x);
  }
  for (const Pose* pose : {&p.T_c1_c2, &p.T_c1_b, &p.T_t_g}) {
    for (int a = 0; a < 3; ++a) v.push_back(pose->translation()(a));
    const Vec3 e = eulerXYZFromRotation(pose->linear()) * kDegPerRad;
    for (int a = 0; a < 3; ++a) v.push_back(e(a));
  }
  return v;
}

const char* const kNames[] = {"alpha1", "beta1", "gamma1", "u01", "v01", "alpha2", "beta2", "gamma2", "u02", "v02",
                              "T_c1_c2.tx", "T_c1_c2.ty", "T_c1_c2.tz", "T_c1_c2.ex", "T_c1_c2.ey", "T_c1_c2.ez",
                              "T_c1_b.tx", "T_c1_b.ty", "T_c1_b.tz", "T_c1_b.ex", "T_c1_b.ey", "T_c1_b.ez",
                              "T_t_g.tx", "T_t_g.ty", "T_t_g.tz", "T_t_g.ex", "T_t_g.ey", "T_t_g.ez"};

double angleDiffDeg(double a, double b) {
  double d = std::fmod(a - b + 540.0, 360.0) - 180.0;
  return std::abs(d);
}

std::string fmt(const char* f, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

std::string tables(unsigned seed) {
  const SystemParameters truth = thesisRig();
  const std::vector<Pose> poses = thesisStudyPoses();
  std::mt19937 rng(seed);
  const SystemObservations all = virtualObservations(truth, poses, thesisTarget(), 0.1, rng);
  struct Row {
    std::string name;
    SystemParameters p;
  };
  std::vector<Row> rows;
  for (const auto& [name, parity] : {std::pair{"Images 1-8", -1}, std::pair{"Images 1, 3, 5, 7", 0},
                                     std::pair{"Images 2, 4, 6, 8", 1}}) {
    SystemObservations o;
    o.model = all.model;
    o.width = all.width;
    o.height = all.height;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (parity >= 0 && static_cast<int>(i % 2) != parity) continue;
      o.T_b_g.push_back(all.T_b_g[i]);
      for (int k = 0; k < 2; ++k) o.corners[k].push_back(all.corners[k][i]);
    }
    rows.push_back({name, calibrateSystem(o, thesisOptions()).final.params});
  }
  rows.push_back({"Truth (the thesis' values)", truth});
  std::ostringstream md;
  for (int k = 0; k < 2; ++k) {
    md << "Table 3." << k + 1 << " analogue: intrinsic parameters, camera " << k + 1 << "\n\n"
       << "| Calibration | alpha | beta | gamma | u0 | v0 |\n|---|---|---|---|---|---|\n";
    for (const Row& r : rows) {
      const Mat3& K = r.p.cam[k].K;
      md << "| " << r.name;
      for (double x : {K(0, 0), K(1, 1), K(0, 1), K(0, 2), K(1, 2)}) md << " | " << fmt("%.4f", x);
      md << " |\n";
    }
    md << "\n";
  }
  for (int q = 0; q < 2; ++q) {
    md << "Table 3." << q + 3 << " analogue: " << (q == 0 ? "T_c1_b (thesis T_b^{c1})" : "T_c1_c2 (thesis T_{c2}^{c1})")
       << ", translation and Euler angles\n\n"
       << "| Calibration | t_x/m | t_y/m | t_z/m | theta_x/deg | theta_y/deg | theta_z/deg |\n|---|---|---|---|---|---|---|\n";
    for (const Row& r : rows) {
      const Pose& p = q == 0 ? r.p.T_c1_b : r.p.T_c1_c2;
      const Vec3 e = eulerXYZFromRotation(p.linear()) * kDegPerRad;
      md << "| " << r.name;
      for (int a = 0; a < 3; ++a) md << " | " << fmt("%.4f", p.translation()(a));
      for (int a = 0; a < 3; ++a) md << " | " << fmt("%.4f", e(a));
      md << " |\n";
    }
    md << "\n";
  }
  return md.str();
}

int study(int argc, char** argv) {
  std::string out = "runs/calib-study";
  int runs = 10, levels = 10;
  double max_sigma = 1.0;
  unsigned seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    if (a == "--out" && v) out = argv[++i];
    else if (a == "--runs" && v) runs = std::atoi(argv[++i]);
    else if (a == "--levels" && v) levels = std::atoi(argv[++i]);
    else if (a == "--max-sigma" && v) max_sigma = std::atof(argv[++i]);
    else if (a == "--seed" && v) seed = static_cast<unsigned>(std::atoi(argv[++i]));
    else {
      std::cerr << "vgfc-calib-study: bad argument '" << a << "'\n"
                << "usage: vgfc-calib-study [--out DIR] [--runs N] [--levels N] [--max-sigma PX] [--seed S]\n";
      return 2;
    }
  }
  if (runs < 1 || levels < 1 || !(max_sigma > 0)) {
    std::cerr << "vgfc-calib-study: --runs and --levels must be >= 1, --max-sigma > 0\n";
    return 2;
  }
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::cerr << "vgfc-calib-study: " << out << ": cannot create the directory (" << ec.message() << ")\n";
    return 2;
  }
  const SystemParameters truth = thesisRig();
  const std::vector<double> tv = figureParameters(truth);
  std::ostringstream csv;
  csv << "sigma_px,run,parameter,truth,error_before,error_after,rms_px\n";
  for (int l = 0; l <= levels; ++l) {
    const double sigma = max_sigma * l / levels;
    for (int r = 0; r < runs; ++r) {
      std::mt19937 rng(seed * 100003u + 1000u * l + r);
      const SystemObservations obs = virtualObservations(truth, thesisStudyPoses(), thesisTarget(), sigma, rng);
      try {
        const CalibrationRun run = calibrateSystem(obs, thesisOptions());
        const std::vector<double> b = figureParameters(run.initial.params), f = figureParameters(run.final.params);
        for (std::size_t p = 0; p < tv.size(); ++p) {
          const bool angle = (p >= 10) && ((p - 10) % 6 >= 3);
          const double eb = angle ? angleDiffDeg(b[p], tv[p]) : std::abs(b[p] - tv[p]);
          const double ea = angle ? angleDiffDeg(f[p], tv[p]) : std::abs(f[p] - tv[p]);
          csv << sigma << "," << r << "," << kNames[p] << "," << tv[p] << "," << eb << "," << ea << ","
              << run.final.rms_px << "\n";
        }
      } catch (const CalibError& e) {
        std::cerr << "vgfc-calib-study: sigma " << sigma << " run " << r << ": " << e.what() << "\n";
      }
    }
    std::cerr << "vgfc-calib-study: sigma " << sigma << " px done\n";
  }
  try {
    vgfc::io::writeFileAtomic(out + "/study.csv", csv.str());
    vgfc::io::writeFileAtomic(out + "/tables.md", tables(seed));
  } catch (const vgfc::io::IoError& e) {
    std::cerr << "vgfc-calib-study: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "vgfc-calib-study: wrote " << out << "/study.csv and " << out << "/tables.md\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return vgfc::guardedMain("vgfc-calib-study", [&] { return study(argc, argv); });
}
