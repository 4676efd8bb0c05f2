#include "calib/chessboard.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace vgfc::calib {

namespace {

// Mean intensity of the image inside the quadrilateral of four corner points (by sampling a
// 5x5 grid of points in its interior).
double quadIntensity(const GrayView& img, const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  double sum = 0.0;
  int n = 0;
  for (int i = 1; i <= 5; ++i)
    for (int j = 1; j <= 5; ++j) {
      const double s = i / 6.0, t = j / 6.0;  // bilinear in the quad a-b-c-d (a, b along x; d below a)
      const Vec2 p = (1 - s) * (1 - t) * a + s * (1 - t) * b + s * t * c + (1 - s) * t * d;
      const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
      if (!img.contains(x, y)) continue;
      sum += img.at(x, y);
      ++n;
    }
  return n > 0 ? sum / n : 0.0;
}

// The half-size of cornerSubPix's search window: 5 (an 11 x 11 window) where the squares are
// large, less where they are small, so that the window does not reach the neighbouring corners
// (which can pull the refined corner towards another corner): half the shortest side of a
// square in the image, at least 2. The sim cell's 20 mm squares at 1.8 m are 7-11 px.
int subPixWindow(const std::vector<cv::Point2f>& pts, const ChessboardTarget& target) {
  double side = 1e9;
  for (int r = 0; r < target.rows; ++r)
    for (int c = 0; c < target.cols; ++c) {
      const cv::Point2f p = pts[static_cast<std::size_t>(r * target.cols + c)];
      if (c + 1 < target.cols) side = std::min(side, cv::norm(pts[static_cast<std::size_t>(r * target.cols + c + 1)] - p));
      if (r + 1 < target.rows) side = std::min(side, cv::norm(pts[static_cast<std::size_t>((r + 1) * target.cols + c)] - p));
    }
  return std::clamp(static_cast<int>(std::floor(0.5 * side)), 2, 5);
}

}  // namespace

ViewCorners halfTurn(const ViewCorners& corners, const ChessboardTarget& target) {
  (void)target;
  return ViewCorners(corners.rbegin(), corners.rend());
}

Chessboard detectChessboard(const GrayView& image, const ChessboardTarget& target, const ChessboardOptions& options) {
  Chessboard out;
  const cv::Mat img(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data), image.stride);
  const cv::Size pattern(target.cols, target.rows);
  std::vector<cv::Point2f> pts;
  bool ok = false;
  try {
    if (options.detector != CornerDetector::kSectorBased)
      ok = cv::findChessboardCorners(img, pattern, pts, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    // Where the classic detector finds nothing (small, dim, steep or blurred boards), the
    // sector-based one often does.
    bool sb = false;
    if (!ok && options.detector != CornerDetector::kClassicSubPix) {
      ok = sb = cv::findChessboardCornersSB(img, pattern, pts, cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
      if (!ok) ok = sb = cv::findChessboardCornersSB(img, pattern, pts, 0);
    }
    // The classic corners always, and in auto the sector-based ones too, are refined by
    // cornerSubPix: on small squares (the thesis' 320 x 240 images, squares of 6-10 px) the
    // sector-based corners alone are 3x worse (rms 0.29 px against 0.08 px on a steep view);
    // --detector sb keeps its own (better on large, sharp squares).
    if (ok && static_cast<int>(pts.size()) == target.corners() && !(sb && options.detector == CornerDetector::kSectorBased)) {
      const int win = subPixWindow(pts, target);
      cv::cornerSubPix(img, pts, cv::Size(win, win), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    }
  } catch (const cv::Exception& e) {
    throw CalibError(std::string("OpenCV cannot search the image for the board: ") + e.what());
  }
  if (!ok || static_cast<int>(pts.size()) != target.corners()) return out;
  ViewCorners c(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) c[i] = Vec2(pts[i].x + options.pixel_offset, pts[i].y + options.pixel_offset);
  const int cols = target.cols, rows = target.rows;
  auto at = [&](const ViewCorners& v, int col, int row) { return v[row * cols + col]; };
  // Handedness: x to y must turn clockwise in the image (z into the board, away from the
  // camera). A mirrored order is fixed by reversing each row.
  const Vec2 dx = at(c, cols - 1, 0) - at(c, 0, 0), dy = at(c, 0, rows - 1) - at(c, 0, 0);
  if (dx.x() * dy.y() - dx.y() * dy.x() < 0) {
    ViewCorners m(c.size());
    for (int r = 0; r < rows; ++r)
      for (int k = 0; k < cols; ++k) m[r * cols + k] = c[r * cols + (cols - 1 - k)];
    c = m;
  }
  // The (+x, +y) square of the origin must be black: compare it with its neighbour along x.
  const double first = quadIntensity(image, at(c, 0, 0), at(c, 1, 0), at(c, 1, 1), at(c, 0, 1));
  const double next = quadIntensity(image, at(c, 1, 0), at(c, 2, 0), at(c, 2, 1), at(c, 1, 1));
  out.ambiguous = (cols + rows) % 2 == 0;
  if (first > next) {
    if (out.ambiguous) {
      // Neither diagonal origin has a black (+x, +y) square: no consistent order exists
      // for this board; keep OpenCV's.
    } else {
      c = halfTurn(c, target);
    }
  }
  out.corners = c;
  out.found = true;
  return out;
}

}  // namespace vgfc::calib
