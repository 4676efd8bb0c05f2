#include "tools/calibrate/report.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/error.hpp"
#include "io/file.hpp"
#include "tools/calibrate/images.hpp"

namespace vgfc::calib {

namespace {

constexpr int kMaxWidth = 1280;

std::string fmt(const char* f, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

void writePng(const std::string& path, const cv::Mat& img) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", img, bytes)) throw io::IoError(path + ": cannot encode the PNG");
  io::writeFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

// The predicted corners of view i in camera k.
std::vector<Vec2> predicted(const ReportInput& in, int i, int k) {
  std::vector<Vec2> p;
  for (const Vec3& m : in.obs->model) p.push_back(predictCorner(in.cal->params, *in.obs, i, k, m));
  return p;
}

cv::Point2f pt(const Vec2& v, double s) { return cv::Point2f(static_cast<float>(v.x() * s), static_cast<float>(v.y() * s)); }

void residualPlot(const std::string& path, const ReportInput& in, int k) {
  const SystemObservations& obs = *in.obs;
  const double s = std::min(1.0, static_cast<double>(kMaxWidth) / obs.width);
  cv::Mat img(static_cast<int>(obs.height * s), static_cast<int>(obs.width * s), CV_8UC3, cv::Scalar(255, 255, 255));
  double sum = 0.0;
  int n = 0;
  for (int i = 0; i < obs.views(); ++i)
    if (obs.seen(k, i)) {
      const std::vector<Vec2> p = predicted(in, i, k);
      for (std::size_t j = 0; j < p.size(); ++j, ++n) sum += (p[j] - obs.corners[k][i][j]).squaredNorm();
    }
  const double rms = n > 0 ? std::sqrt(sum / n) : 0.0;
  // An RMS residual drawn 2 % of the width long.
  const double gain = rms > 0 ? 0.02 * obs.width / rms : 1.0;
  for (int i = 0; i < obs.views(); ++i) {
    if (!obs.seen(k, i)) continue;
    const std::vector<Vec2> p = predicted(in, i, k);
    for (std::size_t j = 0; j < p.size(); ++j) {
      const Vec2& m = obs.corners[k][i][j];
      cv::arrowedLine(img, pt(m, s), pt(m + gain * (p[j] - m), s), cv::Scalar(160, 60, 0), 1, cv::LINE_AA, 0, 0.2);
    }
  }
  const std::string label = "camera " + std::to_string(k + 1) + ": residuals x " + fmt("%.0f", gain) + " (rms " + fmt("%.3f", rms) +
                            " px), measured corner -> predicted";
  cv::putText(img, label, cv::Point(10, 25), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  writePng(path, img);
}

void overlay(const std::string& path, const ReportInput& in, int i, int k) {
  const io::PgmImage g = readGrayImage(in.dataset->dir + "/" + in.images[i][k]);
  cv::Mat grey(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(g.pixels.data())), img;
  cv::cvtColor(grey, img, cv::COLOR_GRAY2BGR);
  const double s = std::min(1.0, static_cast<double>(kMaxWidth) / g.width);
  if (s < 1.0) cv::resize(img, img, cv::Size(), s, s, cv::INTER_AREA);
  const std::vector<Vec2> p = predicted(in, i, k);
  const ViewCorners& m = in.obs->corners[k][i];
  for (std::size_t j = 0; j < p.size(); ++j) {
    cv::circle(img, pt(m[j], s), 4, cv::Scalar(0, 200, 0), 1, cv::LINE_AA);
    cv::drawMarker(img, pt(p[j], s), cv::Scalar(0, 0, 255), cv::MARKER_CROSS, 7, 1, cv::LINE_AA);
    cv::line(img, pt(m[j], s), pt(m[j] + 10.0 * (p[j] - m[j]), s), cv::Scalar(0, 220, 255), 1, cv::LINE_AA);
  }
  const std::string label = in.images[i][k] + ": rms " + fmt("%.3f", in.cal->view_rms_px[k][i]) +
                            " px; green measured, red predicted, yellow the difference x 10";
  cv::putText(img, label, cv::Point(10, 25), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
  writePng(path, img);
}

std::string markdown(const ReportInput& in) {
  const SystemObservations& obs = *in.obs;
  const SystemCalibration& c = *in.cal;
  std::string md = "# vgfc-calibrate report\n\n";
  md += "- dataset: `" + in.dataset->dir + "`, mode " + toString(obs.mode) + ", " + std::to_string(obs.cameras) + " camera(s), " +
        std::to_string(obs.views()) + " views used, " + std::to_string(obs.width) + " x " + std::to_string(obs.height) + " px\n";
  md += "- camera model: distortion " + std::string(toString(in.model.distortion)) + (in.model.skew ? ", skew estimated" : ", skew 0") + "\n";
  md += "- rms " + fmt("%.3f", c.rms_px) + " px over " + std::to_string(c.corners) + " corners\n";
  if (hasRobot(obs.mode)) {
    md += "- robot error model: " + std::string(toString(c.robot_error));
    md += c.holdout_rms_px >= 0 ? ", held-out rms " + fmt("%.3f", c.holdout_rms_px) + " px (" + std::to_string(c.folds) +
                                      "-fold: fitted without a fold, the fold's corners predicted through the robot poses)\n"
                                : ", no held-out figure (too few poses for the folds)\n";
    const Vec6 sd = c.pose_error_covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    md += "- robot pose error (per axis, flange frame): " + fmt("%.4f", sd.head<3>().norm() / std::sqrt(3.0) * 180.0 / M_PI) + " deg, " +
          fmt("%.3f", sd.tail<3>().norm() / std::sqrt(3.0) * 1e3) + " mm RMS" +
          (sd.isZero() ? " (the poses are exact to within the corner noise)" : "") + "\n";
    if (!c.candidates.empty()) {
      md += "\n| robot error model | prior (deg) | held-out rms (px) | chosen |\n|---|---|---|---|\n";
      for (const CandidateScore& s : c.candidates)
        md += "| " + std::string(toString(s.model)) + " | " + (s.model == RobotErrorModel::kFirstOrder ? fmt("%.4f", s.prior_rad * 180.0 / M_PI) : "-") +
              " | " + fmt("%.3f", s.holdout_rms_px) + " | " + (s.chosen ? "yes" : "") + " |\n";
    }
  }
  md += "\n## Distortion\n\n";
  for (const ModelTest& t : in.distortion) {
    md += "- camera " + std::to_string(t.camera + 1) + ": " + toString(t.model.distortion) + ", image fit rms " + fmt("%.3f", t.rms_px) + " px";
    if (t.tested()) md += "; with " + std::string(toString(t.next.distortion)) + " it would be " + fmt("%.3f", t.next_rms_px) + " px";
    md += t.significant() ? " **(unmodelled distortion: the residuals have a radial pattern)**\n" : "\n";
  }
  md += "\n## Skew\n\n";
  const ModelTest& t = in.skew;
  md += t.tested() ? "- skew 0, rms " + fmt("%.3f", t.rms_px) + " px; with the skew estimated it would be " + fmt("%.3f", t.next_rms_px) + " px (score statistic " + fmt("%.0f", t.statistic) + ", " + std::to_string(t.dof) + " dof)"
                   : std::string("- skew estimated (--skew)");
  md += t.significant() ? " **(unmodelled skew: the pixel grid is sheared, --skew)**\n" : "\n";
  if (!in.notes.empty()) {
    md += "\n## Warnings\n\n";
    for (const std::string& n : in.notes) md += "- " + n + "\n";
  }
  md += "\n## Views\n\n| view | " + std::string(obs.cameras == 2 ? "cam1 rms (px) | cam2 rms (px) |\n|---|---|---|\n" : "cam1 rms (px) |\n|---|---|\n");
  for (int i = 0; i < obs.views(); ++i) {
    md += "| " + std::to_string(in.view_numbers[i]);
    for (int k = 0; k < obs.cameras; ++k) md += " | " + (obs.seen(k, i) ? fmt("%.3f", c.view_rms_px[k][i]) : std::string("-"));
    md += " |\n";
  }
  md += "\nResiduals: ";
  for (int k = 0; k < obs.cameras; ++k) md += "![camera " + std::to_string(k + 1) + "](residuals_cam" + std::to_string(k + 1) + ".png) ";
  md += "\n\nOverlays: `overlays/` (green measured, red predicted, yellow the difference x 10).\n";
  return md;
}

}  // namespace

void writeReport(const std::string& dir, const ReportInput& in) {
  std::error_code ec;
  std::filesystem::create_directories(dir + "/overlays", ec);
  if (ec) throw io::IoError(dir + ": cannot create the report directory: " + ec.message());
  try {
    for (int k = 0; k < in.obs->cameras; ++k) residualPlot(dir + "/residuals_cam" + std::to_string(k + 1) + ".png", in, k);
    for (int i = 0; i < in.obs->views(); ++i)
      for (int k = 0; k < in.obs->cameras; ++k)
        if (in.obs->seen(k, i)) {
          char name[64];
          std::snprintf(name, sizeof name, "/overlays/cam%d_%03d.png", k + 1, in.view_numbers[i]);
          overlay(dir + name, in, i, k);
        }
  } catch (const cv::Exception& e) {
    throw io::IoError(dir + ": OpenCV cannot draw the report: " + e.what());
  }
  io::writeFileAtomic(dir + "/report.md", markdown(in));
}

}  // namespace vgfc::calib
