#include "mission/draw/draw_config.hpp"

#include "cell/thesis_cell.hpp"

namespace vgfc::mission::draw {

const ParamDef kDrawParams[kDrawParamCount] = {
    {"FORCE_REF_N", ParamType::kFloat, 0.2, 10.0, 2.0, "N", "draw mission: contact force reference F_r (2.47)", false},
    {"DRAW_SPEED", ParamType::kFloat, 0.005, 0.1, 0.04, "m/s", "draw mission: the pen's speed limit along a line", false},
    {"DRAW_KV", ParamType::kFloat, 0.2, 10.0, 1.5, "1/s", "draw mission: K_v of the drawing servo (2.49)", false},
    {"GRASP_KV", ParamType::kFloat, 0.2, 10.0, 2.0, "1/s", "draw mission: K_v of the grasp and transfer servo (2.24)", false},
    {"DRAW_HOLD_S", ParamType::kFloat, 0.1, 30.0, 2.0, "s", "draw mission: longest hold for a lost feature", false},
    {"DRAW_6DOF", ParamType::kBool, 0.0, 1.0, 0.0, "", "draw mission: the pen's axis follows the board's normal (else held vertical)", false},
    {"FORCE_MODE", ParamType::kInt, 0, 1, 0, "", "draw mission: the law in contact, 0 direct (2.47), 1 impedance", true},
};

bool DrawParams::attach(ParamTable* table) {
  table_ = table;
  base_ = table_->find(kDrawParams[0].name);
  if (base_ < 0) base_ = table_->add(kDrawParams, kDrawParamCount);
  if (base_ < 0) return false;
  // The contact force is held below the force that trips the e-stop.
  return table_->find("SAFE_FORCE_MAX") < 0 || table_->addRelation("FORCE_REF_N", "SAFE_FORCE_MAX");
}

DrawConfig defaultDrawConfig() {
  DrawConfig c;
  // The (2.51) rows' errors (the calibration's, the band model's: tenths of a millimetre in
  // height) last as long as the pen's view changes little, about a second, not the tracker's
  // 0.1 s: counted as correlated over that long, they help the estimate while it is unsure
  // without pulling the final slope (0.2 -> 0.05 deg at 15 Hz, where they weigh most).
  c.force.plane.vision_correlation_s = 1.0;
  // The pen, its gripper and the board set k_z (docs/force-control.md): learnt at the first
  // touch-down, where the pen stays on the first dot while the probe lasts.
  c.force.estimate_stiffness = true;
  c.tip_mark_g = cell::tipMarkInGripper();
  c.tip_g = cell::penInGripper().translation();
  c.pen_in_gripper = cell::penInGripper();
  // Black marks and dots (grey 30-40) on light surfaces (150-200), the table and the ink
  // mid-grey (about 100): a fixed threshold below the ink, as section 2.3's I_t. A frame-wide
  // Otsu threshold would split the table from the board instead.
  c.acquire.threshold_mode = ThresholdMode::kFixed;
  c.acquire.fixed_threshold = kScanThreshold;
  // The thesis' dots are 2 mm in radius, about 0.85 px at 2 m: a blob may be a single pixel.
  c.acquire.min_area_px = 1;
  c.acquire.max_elongation = 4.0;  // a 1 x 3 px blob is a dot too
  c.acquire.min_fill = 0.4;
  c.acquire.max_fill = 2.5;
  // The gripper's dots: the local threshold, from each dot's own core and surroundings (the
  // 2 mm dots, about 0.85 px in radius, are as light as 75-95 grey on a 150 face when they
  // fall across pixels), which does not depend on where the window sits, so a replay of the
  // recorded frames (vgfc-track --tracker draw) finds the dots where the loop did; 9 x 9 (the
  // thesis' 15 x 15 reaches the edges of the gripper's face, whose table-to-face step then
  // takes the threshold), single-pixel blobs allowed, and areas that vary by the pixel phase
  // (1 to 3 px) not taken for a wrong blob.
  TrackerConfig& dots = c.dot_tracking;
  dots.blob.threshold_mode = ThresholdMode::kLocal;
  dots.blob.min_area_px = 1;
  dots.blob.window_size = 9;
  dots.blob.max_elongation = 4.0;  // a 1 x 3 px blob is a dot too (its shape is the pixel phase)
  dots.max_area_ratio = 4.0;
  // The tip mark is the band round the pen: 8 mm tall and 16 mm wide, a 7 x 2 px bar or an L
  // of two faces, in a window that holds it whole. It crosses the table, the board's edge and
  // the ink, so a window's own threshold would split those: a fixed one below the ink, and the
  // weights I_t - I of section 2.3 (a black band of many pixels needs no rim pixels).
  TrackerConfig& band = c.band_tracking;
  band = dots;
  band.blob.window_size = 21;
  band.blob.threshold_mode = ThresholdMode::kFixed;
  band.blob.fixed_threshold = kBandThreshold;
  band.blob.weight = CentroidWeight::kThreshold;
  band.blob.max_elongation = 5.0;
  band.max_area_ratio = 3.0;
  return c;
}

}  // namespace vgfc::mission::draw
