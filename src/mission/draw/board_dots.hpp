// The board's dots in both cameras (the acquire phase): the user's black dots are the dark
// blobs that pair up across the cameras into points on one plane at table height. Pairs of
// candidates (one per camera) are allowed by the epipolar residual of the calibrated rig within
// a gate, a triangulated point (camera/triangulation) in front of both cameras and blobs of
// alike areas; the one-to-one choice of minimum total squared residual (vision/acquire
// minCostAssignment) pairs every blob, whatever it belongs to; then pairs outside a height band
// above the table or inside the exclusion discs (the pen holder, whose marks and pen ring are
// dark blobs too) are dropped, then the plane test: with more than
// three dots, a dot further than plane_tolerance_m from the least-squares plane of the others
// is dropped (of several, the one whose removal leaves the least tilted plane: a wrong pair
// along an epipolar line triangulates centimetres off the board), and a plane steeper than
// max_tilt_rad is refused. The number of dots is not known beforehand.
// No allocation; bounded work (kMaxAssign candidates per camera).
#pragma once

#include "base/named_enum.hpp"
#include "base/static_vector.hpp"
#include "camera/stereo.hpp"
#include "mission/draw/dot_path.hpp"
#include "vision/acquire.hpp"

namespace vgfc::mission::draw {

struct BoardDotParams {
  double max_epipolar_px = 2.0;
  double min_z_m = 1.12;             // the height band of the board's surface (base z)
  double max_z_m = 1.32;
  double max_area_ratio = 2.5;       // larger / smaller blob area of a pair ...
  int max_area_difference_px = 3;    // ... or their difference
  double plane_tolerance_m = 0.006;  // a dot further from the others' plane is a wrong pair
  double max_tilt_rad = 0.55;        // 31.5 deg (the steepest scene board is 30 deg): a steeper
                                     // plane of three or more dots is refused
};

// A disc in the XY plane of the base frame where no board dot can be (the pen holder).
struct ExclusionDisc {
  Vec2 centre_xy = Vec2::Zero();
  double radius_m = 0.0;
};

#define VGFC_DRAW_BOARD_DOT_STATUS(X)                                     \
  X(kOk, "ok")                                                            \
  X(kTooFew, "too few board dots")                                        \
  X(kTooMany, "more board dots than the mission can draw")                \
  X(kSteep, "the board dots' plane is steeper than a board on the table") \
  X(kBadInput, "bad input")
VGFC_NAMED_ENUM(BoardDotStatus, int, VGFC_DRAW_BOARD_DOT_STATUS)

struct BoardDot {
  Vec3 X_b = Vec3::Zero();
  Vec2 uv1 = Vec2::Zero(), uv2 = Vec2::Zero();  // its images in cameras 1 and 2
  int blob1 = -1, blob2 = -1;                   // indices into the two blob lists
};

struct BoardDots {
  BoardDotStatus status = BoardDotStatus::kBadInput;
  StaticVector<BoardDot, kMaxBoardDots> dot;
  int pairs = 0;       // pairs chosen before the plane test
  int off_plane = 0;   // pairs the plane test dropped
  double plane_rms_m = 0.0;  // of the kept dots about their plane (three or more)
  double tilt_rad = 0.0;     // of that plane
};

// skip1 / skip2 (optional, one flag per blob of each list): blobs already taken by another
// object (the holder's marks). min_count: fewer dots is kTooFew; more than kMaxBoardDots is
// kTooMany (the dots are still listed, the first kMaxBoardDots by camera 1 order).
BoardDotStatus findBoardDots(const StereoRig& rig, const BlobList& list1, const BlobList& list2,
                             const bool* skip1, const bool* skip2, const ExclusionDisc* exclusions,
                             int n_exclusions, const BoardDotParams& params, int min_count, BoardDots* out);

// The least-squares plane Z = p1 X + p2 Y + p4 through n >= 3 points (false if they are
// collinear or n < 3); *rms_m the residual's RMS along z.
bool fitPlane(const Vec3* points_b, int n, Vec3* p1_p2_p4, double* rms_m = nullptr);

}  // namespace vgfc::mission::draw
