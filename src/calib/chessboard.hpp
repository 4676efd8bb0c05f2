// Chessboard corners for vgfc-calibrate, with OpenCV (host only: the firmware never links it).
//
// Three choices:
//   classic  findChessboardCorners + cornerSubPix (a window of half-size 5, or half the smallest
//            square's side in the image when that is less);
//   sb       findChessboardCornersSB with CALIB_CB_EXHAUSTIVE | CALIB_CB_ACCURACY, then with no
//            flags where that finds nothing (CALIB_CB_NORMALIZE_IMAGE is not used: on real
//            1928 x 1208 images it loses most boards); its corners are sub-pixel already;
//   auto     classic, and sb's corners where classic finds no board (the default).
// Their accuracy on rendered images is measured in tests/unit/test_calib_chessboard.cpp and
// docs/results/calibration.md: classic is the more accurate there (0.05 vs 0.07 px RMS, 0.11 vs
// 0.19 px worst) and some 50 times faster at 1920 x 1200, so auto tries it first. (On the real
// KUKA images sb's corners fit better, 0.09 against 0.19 px: docs/results/calibration.md.)
// Pixel convention: OpenCV, project() (camera/pinhole.hpp), the blob extractor and the sim's
// renderer all put the centre of pixel (0, 0) at (0, 0), so no offset is added by default
// (pixel_offset is there for images from a camera with another convention).
// The order is fixed by the target frame (docs/calibration.md), whatever the view: corner j = r cols + c
// with x along the rows of cols corners, the frame right-handed with z into the board (so x to
// y turns clockwise in the image, v down), and the origin at the inner corner whose (+x, +y)
// square is black. When (cols + rows) is even the board looks the same turned by 180 deg and
// the black square cannot tell the two orders apart; `ambiguous` then says so and the caller
// resolves it from the robot motion (calib/half_turns.hpp).
#pragma once

#include <cstdint>

#include "base/image.hpp"
#include "base/named_enum.hpp"
#include "calib/target.hpp"

namespace vgfc::calib {

#define VGFC_CORNER_DETECTORS(X) X(kAuto, "auto") X(kClassicSubPix, "classic") X(kSectorBased, "sb")
VGFC_NAMED_ENUM(CornerDetector, std::uint8_t, VGFC_CORNER_DETECTORS)

struct ChessboardOptions {
  CornerDetector detector = CornerDetector::kAuto;
  double pixel_offset = 0.0;  // added to OpenCV's coordinates (see above)
};

struct Chessboard {
  bool found = false;
  bool ambiguous = false;  // 180-deg symmetric board: the order may be turned by a half turn
  ViewCorners corners;     // target order
};

// Throws CalibError for an image OpenCV cannot search (its message).
Chessboard detectChessboard(const GrayView& image, const ChessboardTarget& target, const ChessboardOptions& options = {});

// The same corners with the origin moved to the opposite corner (a half turn about z).
ViewCorners halfTurn(const ViewCorners& corners, const ChessboardTarget& target);

}  // namespace vgfc::calib
