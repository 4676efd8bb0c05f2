// Step 1 of the calibration (thesis 2.2, after Zhang): one camera from n >= 3 views of the
// planar target.
//   - homographies H_i by the normalised DLT and its refinement (camera/homography.hpp);
//   - the closed form (2.3)-(2.4): V b = 0 solved by SVD, K with skew from b;
//   - the extrinsics of each view from (2.2): r1, r2, t from K^{-1} h, r3 = r1 x r2, and the
//     rotation nearest [r1 r2 r3] by SVD;
//   - the maximum-likelihood refinement over the camera (its CameraModel: K with or without
//     skew, the distortion coefficients) and the n views: the camera mode of the joint
//     problem (rig_problem.hpp).
// Host / init-time code: allocates, throws CalibError with a message naming what is missing.
#pragma once

#include <vector>

#include "calib/parameters.hpp"
#include "calib/target.hpp"
#include "camera/pinhole.hpp"
#include "math/types.hpp"

namespace vgfc::calib {

// The closed forms, from the most general down (each needs fewer views and is stabler on the
// small, distant targets of section 3.1, where the general one can fail at high noise).
enum class ClosedForm {
  kSkew,          // (2.3)-(2.4) as printed: all of b, n >= 3 views
  kZeroSkew,      // B12 = 0 (gamma = 0), n >= 3 views
  kCentredNoSkew, // gamma = 0 and the principal point at `centre` (OpenCV's initialisation)
  kFocalSearch    // not a closed form: alpha = beta searched, principal point at the centre (system.cpp)
};

struct CameraCalibration {
  Camera camera;
  ClosedForm closed_form = ClosedForm::kSkew;  // the closed form that initialised it
  std::vector<Pose> T_c_t;  // per view: target -> camera
  double rms_px = 0.0;      // RMS reprojection error over all corners
};

// The homography of one view (model points have z = 0), refined on the reprojection error.
Mat3 targetHomography(const std::vector<Vec3>& model, const ViewCorners& corners);


// K from the homographies by (2.3)-(2.4). `centre` is the image centre (for kCentredNoSkew)
// or a point near the principal point that conditions the system (any, if null).
Mat3 intrinsicsFromHomographies(const std::vector<Mat3>& homographies, ClosedForm form = ClosedForm::kSkew,
                                const Vec2* centre = nullptr);

// T_c_t of a view from K and its homography (2.2), the rotation projected by SVD; the target
// in front of the camera.
Pose extrinsicsFromHomography(const Mat3& k, const Mat3& h);

// Homographies, closed form and extrinsics (no refinement). The closed forms are tried in the
// order above until one gives a physical K (B positive definite); `image_centre` (optional)
// enables the last.
CameraCalibration calibrateCameraClosedForm(const std::vector<Vec3>& model, const std::vector<ViewCorners>& views,
                                            const Vec2* image_centre = nullptr);

struct RefineOptions {
  CameraModel model;  // the default: k1, k2 and no skew (OpenCV's calibrateCamera with FIX_K3, ZERO_TANGENT_DIST)
  int max_iterations = 100;
};

// The ML refinement of `initial` over the camera and every view.
CameraCalibration refineCamera(const std::vector<Vec3>& model, const std::vector<ViewCorners>& views,
                               const CameraCalibration& initial, const RefineOptions& options = {});

// RMS reprojection error of a camera and its view poses.
double reprojectionRms(const Camera& cam, const std::vector<Pose>& T_c_t, const std::vector<Vec3>& model,
                       const std::vector<ViewCorners>& views);

}  // namespace vgfc::calib
