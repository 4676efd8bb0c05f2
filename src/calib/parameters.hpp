// The parameter vectors of the calibration optimisers.
//
// Rotations: minimal, R = R0 Exp(w) with w in R^3 starting at 0 (Exp = rotationFromAngleAxis),
// so the three parameters stay small and far from the pi singularity. Derivatives through the
// right Jacobian of SO(3):
//   d(R p)/dw   = -R [p]x Jr(w)      (a "forward" pose  x' = R p + t)
//   d(R^T q)/dw = [R^T q]x Jr(w)     (an "inverse" pose x' = R^T (q - t))
// A camera: the entries of its model (CameraModel) out of the full list
//   alpha, beta, gamma, u0, v0 (K, App. A), k1, k2, p1, p2, k3 (camera/pinhole.hpp);
// the entries a model does not estimate stay at the camera's value (0 for a fresh camera).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/named_enum.hpp"
#include "camera/pinhole.hpp"
#include "math/rotation.hpp"
#include "math/types.hpp"

namespace vgfc::calib {

// Jr(w) = I - (1 - cos a)/a^2 [w]x + (a - sin a)/a^3 [w]x^2, a = |w| (series near 0).
Mat3 rightJacobianSO3(const Vec3& w);

// none: the thesis' pinhole (2.1); k1k2: radial k1, k2 (section 2.2; OpenCV's calibrateCamera
// with CALIB_FIX_K3 | CALIB_ZERO_TANGENT_DIST); k1k2k3: radial k1, k2, k3 (CALIB_ZERO_TANGENT_DIST);
// plumb_bob: OpenCV's default five, k1 k2 p1 p2 k3 (ROS's "plumb_bob").
#define VGFC_DISTORTION_MODELS(X) X(kNone, "none") X(kK1K2, "k1k2") X(kK1K2K3, "k1k2k3") X(kPlumbBob, "plumb_bob")
VGFC_NAMED_ENUM(DistortionModel, std::uint8_t, VGFC_DISTORTION_MODELS)

struct CameraModel {
  DistortionModel distortion = DistortionModel::kK1K2;
  bool skew = false;  // estimate gamma (else held at the camera's value, 0)
};
// The thesis' camera (2.1)-(2.4), section 3.1: skew, no distortion.
inline CameraModel thesisCameraModel() { return {DistortionModel::kNone, true}; }

constexpr int kCameraEntries = 10;  // alpha beta gamma u0 v0 k1 k2 p1 p2 k3
extern const char* const kCameraEntryNames[kCameraEntries];
using CameraEntries = Eigen::Matrix<double, kCameraEntries, 1>;
CameraEntries cameraEntries(const Camera& cam);
Camera cameraFromEntries(const CameraEntries& e);

// The full-list indices a model estimates, in order.
std::vector<int> cameraFreeEntries(const CameraModel& model);
int cameraParameterCount(const CameraModel& model);
void cameraToParameters(const Camera& cam, const CameraModel& model, double* p);
// `base` supplies the entries the model holds fixed.
Camera cameraFromParameters(const double* p, const CameraModel& model, const Camera& base = Camera{});

// d(u, v) / d(every entry of the full list) at the camera point x_c.
Eigen::Matrix<double, 2, kCameraEntries> intrinsicJacobian(const Camera& cam, const Vec3& x_c);

}  // namespace vgfc::calib
