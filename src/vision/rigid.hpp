// The rigid transform that best maps model points onto measured points in the least-squares
// sense (Arun, Huang and Blostein; Umeyama without scale): the object pose from triangulated
// features, for acquisition by a model and the pose-based grasp reference. No allocation.
#pragma once

#include "math/types.hpp"

namespace vgfc {

// T with measured[i] ~ T model[i], minimising sum |T model[i] - measured[i]|^2. False (and *t
// untouched) for fewer than 3 points, non-finite input, or collinear model points (the
// rotation about their line is then unobservable). rms_m: the residual RMS, if given.
bool fitRigidTransform(const Vec3* model, const Vec3* measured, int n, Pose* t, double* rms_m = nullptr);

}  // namespace vgfc
