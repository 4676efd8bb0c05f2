// The planar chessboard target (docs/calibration.md): cols x rows inner corners, square size s. The
// target frame t has its origin at the inner corner whose (+x, +y) square is black, x along a
// row of corners, y along a column, z into the board. Corner j = r * cols + c lies at
// (c s, r s, 0): the model points M_j of (2.1)-(2.8), in this order everywhere in src/calib.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/named_enum.hpp"
#include "math/types.hpp"

namespace vgfc::calib {

// Where the target is mounted in a robot dataset: on the gripper, the cameras fixed in the
// cell (eye-to-hand, the thesis' rig), or fixed in the cell, the cameras on the gripper
// (eye-in-hand).
#define VGFC_TARGET_MOUNTS(X) X(kGripper, "gripper") X(kWorld, "world")
VGFC_NAMED_ENUM(TargetMount, std::uint8_t, VGFC_TARGET_MOUNTS)

struct ChessboardTarget {
  int cols = 8;  // inner corners along x
  int rows = 6;  // inner corners along y
  double square_m = 0.016;
  TargetMount mount = TargetMount::kGripper;

  int corners() const { return cols * rows; }
};

// The image corners of one view, in model-point order; empty: the target was not seen.
using ViewCorners = std::vector<Vec2>;

// The model points M_j (z = 0), j = r * cols + c. Allocates (init time).
std::vector<Vec3> modelPoints(const ChessboardTarget& target);

// Calibration errors that a user can act on (too few views, unobservable poses, ...): the
// message says what is missing. Host and init-time code only; never thrown in the loop.
struct CalibError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace vgfc::calib
