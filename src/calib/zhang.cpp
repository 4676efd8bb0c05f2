#include "calib/zhang.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "calib/least_squares.hpp"
#include "calib/parameters.hpp"
#include "calib/rig_problem.hpp"
#include "camera/homography.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace vgfc::calib {

namespace {

using Vec6d = Eigen::Matrix<double, 6, 1>;

// v_ij of section 2.2: h_i^T B h_j = v_ij^T b, b = (B11, B12, B22, B13, B23, B33).
Vec6d vij(const Mat3& h, int i, int j) {
  const Vec3 a = h.col(i), c = h.col(j);
  Vec6d v;
  v << a(0) * c(0), a(0) * c(1) + a(1) * c(0), a(1) * c(1), a(2) * c(0) + a(0) * c(2),
      a(2) * c(1) + a(1) * c(2), a(2) * c(2);
  return v;
}

void checkViews(const std::vector<Vec3>& model, const std::vector<ViewCorners>& views) {
  if (views.size() < 3)
    throw CalibError("camera calibration needs at least 3 views of the target, got " +
                     std::to_string(views.size()));
  for (std::size_t i = 0; i < views.size(); ++i)
    if (views[i].size() != model.size())
      throw CalibError("view " + std::to_string(i) + " has " + std::to_string(views[i].size()) +
                       " corners, the target has " + std::to_string(model.size()));
}

}  // namespace

Mat3 targetHomography(const std::vector<Vec3>& model, const ViewCorners& corners) {
  std::vector<Vec2> plane(model.size());
  for (std::size_t j = 0; j < model.size(); ++j) plane[j] = model[j].head<2>();
  Mat3 h;
  const int n = static_cast<int>(model.size());
  HomographyStatus s = homographyDlt(plane.data(), corners.data(), n, &h);
  if (s == HomographyStatus::kOk) s = refineHomography(plane.data(), corners.data(), n, &h);
  if (s != HomographyStatus::kOk) throw CalibError(std::string("target homography: ") + toString(s));
  return h;
}

Mat3 intrinsicsFromHomographies(const std::vector<Mat3>& homographies, ClosedForm form, const Vec2* centre) {
  const int n = static_cast<int>(homographies.size());
  const int unknowns = form == ClosedForm::kSkew ? 6 : form == ClosedForm::kZeroSkew ? 5 : 3;
  if (2 * n < unknowns - 1 || n < 2)
    throw CalibError("the closed form (2.3)-(2.4) needs at least " + std::to_string((unknowns + 1) / 2) +
                     " views, got " + std::to_string(n));
  // Condition the system: pixels scaled by 1/s about c (N upper triangular, so N K is again an
  // intrinsic matrix); for kCentredNoSkew c is the assumed principal point, which N sends to 0.
  Vec2 c = Vec2::Zero();
  for (const Mat3& h : homographies) c += h.col(2).hnormalized();
  c /= n;
  if (centre != nullptr) c = *centre;
  else if (form == ClosedForm::kCentredNoSkew) throw CalibError("the centred closed form needs the image size");
  double s = 1.0;
  for (const Mat3& h : homographies) s = std::max(s, (h.col(2).hnormalized() - c).norm());
  s *= 4.0;
  Mat3 nrm;
  nrm << 1.0 / s, 0.0, -c.x() / s, 0.0, 1.0 / s, -c.y() / s, 0.0, 0.0, 1.0;
  // Columns of b = (B11, B12, B22, B13, B23, B33) kept by each form.
  static constexpr int kSkewCols[6] = {0, 1, 2, 3, 4, 5};
  static constexpr int kZeroSkewCols[5] = {0, 2, 3, 4, 5};
  static constexpr int kCentredCols[3] = {0, 2, 5};
  const int* cols = form == ClosedForm::kSkew ? kSkewCols : form == ClosedForm::kZeroSkew ? kZeroSkewCols : kCentredCols;
  Eigen::MatrixXd v(2 * n, unknowns);
  for (int i = 0; i < n; ++i) {
    Mat3 h = nrm * homographies[i];
    h /= h.norm();
    const Vec6d a = vij(h, 0, 1), d = vij(h, 0, 0) - vij(h, 1, 1);  // (2.3), (2.4)
    for (int q = 0; q < unknowns; ++q) {
      v(2 * i, q) = a(cols[q]);
      v(2 * i + 1, q) = d(cols[q]);
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(v, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (sv.size() < unknowns || !(sv(unknowns - 2) > 1e-9 * sv(0)))
    throw CalibError("the views do not determine K (V b = 0 has no unique solution): the target "
                     "must be seen in at least 3 clearly different orientations");
  Vec6d b = Vec6d::Zero();
  for (int q = 0; q < unknowns; ++q) b(cols[q]) = svd.matrixV()(q, unknowns - 1);
  if (b(0) < 0) b = -b;  // B = K^-T K^-1 is positive definite
  const double b11 = b(0), b12 = b(1), b22 = b(2), b13 = b(3), b23 = b(4), b33 = b(5);
  const double d = b11 * b22 - b12 * b12;
  const double v0 = (b12 * b13 - b11 * b23) / d;
  const double lambda = b33 - (b13 * b13 + v0 * (b12 * b13 - b11 * b23)) / b11;
  if (!(d > 0.0) || !(b11 > 0.0) || !(lambda / b11 > 0.0))
    throw CalibError("the closed-form intrinsics are not physical (B not positive definite): the "
                     "views are too similar or the corners too noisy");
  const double alpha = std::sqrt(lambda / b11);
  const double beta = std::sqrt(lambda * b11 / d);
  const double gamma = -b12 * alpha * alpha * beta / lambda;
  const double u0 = gamma * v0 / beta - b13 * alpha * alpha / lambda;
  const Mat3 kn = intrinsicMatrix(alpha, beta, gamma, u0, v0);
  const Mat3 k = nrm.inverse() * kn;
  if (!k.allFinite()) throw CalibError("the closed-form intrinsics are not finite");
  return k;
}

Pose extrinsicsFromHomography(const Mat3& k, const Mat3& h) {
  const Mat3 kinv = k.inverse();
  const Vec3 a1 = kinv * h.col(0), a2 = kinv * h.col(1), a3 = kinv * h.col(2);
  double l = 1.0 / a1.norm();
  if (a3.z() * l < 0.0) l = -l;  // the target in front of the camera
  const Vec3 r1 = l * a1, r2 = l * a2;
  Mat3 r;
  r << r1, r2, r1.cross(r2);
  return makePose(projectToRotation(r), l * a3);
}

CameraCalibration calibrateCameraClosedForm(const std::vector<Vec3>& model, const std::vector<ViewCorners>& views,
                                            const Vec2* image_centre) {
  checkViews(model, views);
  std::vector<Mat3> hs;
  for (const ViewCorners& v : views) hs.push_back(targetHomography(model, v));
  CameraCalibration out;
  bool found = false;
  std::string why;
  for (ClosedForm form : {ClosedForm::kSkew, ClosedForm::kZeroSkew, ClosedForm::kCentredNoSkew}) {
    if (form == ClosedForm::kCentredNoSkew && image_centre == nullptr) break;
    try {
      out.camera.K = intrinsicsFromHomographies(hs, form, image_centre);
      out.closed_form = form;
      found = true;
      break;
    } catch (const CalibError& e) {
      if (why.empty()) why = e.what();
    }
  }
  if (!found) throw CalibError(why);
  for (const Mat3& h : hs) out.T_c_t.push_back(extrinsicsFromHomography(out.camera.K, h));
  out.rms_px = reprojectionRms(out.camera, out.T_c_t, model, views);
  return out;
}

double reprojectionRms(const Camera& cam, const std::vector<Pose>& T_c_t, const std::vector<Vec3>& model,
                       const std::vector<ViewCorners>& views) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < views.size(); ++i)
    for (std::size_t j = 0; j < model.size(); ++j, ++n)
      sum += (project(cam, T_c_t[i] * model[j]) - views[i][j]).squaredNorm();
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

CameraCalibration refineCamera(const std::vector<Vec3>& model, const std::vector<ViewCorners>& views,
                               const CameraCalibration& initial, const RefineOptions& options) {
  checkViews(model, views);
  SystemObservations obs;
  obs.mode = RigMode::kCamera;
  obs.cameras = 1;
  obs.model = model;
  obs.corners[0] = views;
  SystemParameters start;
  start.cam[0] = initial.camera;
  if (!options.model.skew) start.cam[0].K(0, 1) = 0.0;
  start.T_c1_t = initial.T_c_t;
  RigLayout layout;
  layout.camera = options.model;
  const RigProblem problem(obs, start, layout);
  Eigen::VectorXd x = problem.initialVector();
  LeastSquaresOptions lso;
  lso.max_iterations = options.max_iterations;
  solveLeastSquares(problem, &x, lso);
  const SystemParameters p = problem.decode(x);
  CameraCalibration out;
  out.camera = p.cam[0];
  out.T_c_t = p.T_c1_t;
  if (out.camera.K(0, 0) < 0) {
    // The exact symmetry K D, D T_c_t (D = diag(-1, -1, 1); the tangential terms, even in x_n,
    // change sign): keep alpha > 0.
    const Mat3 d = Vec3(-1, -1, 1).asDiagonal();
    out.camera.K = out.camera.K * d;
    out.camera.p1 = -out.camera.p1;
    out.camera.p2 = -out.camera.p2;
    for (Pose& q : out.T_c_t) q = makePose(d * q.linear(), d * q.translation());
  }
  out.rms_px = reprojectionRms(out.camera, out.T_c_t, model, views);
  return out;
}

}  // namespace vgfc::calib
