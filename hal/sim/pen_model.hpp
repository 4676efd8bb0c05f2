// The pen as the simulated cameras see it: a light square body above an 8 mm felt tip, and a
// black band 20 mm wide round it at the tip mark (cell::kPenTipMarkHeight_m), about as tall as
// it is wide in the images: a compact blob. The cell's scene (cell.cpp) and the band model's
// test (test_mission_models) render this one pen. Init-time.
#pragma once

#include "hal/sim/render.hpp"
#include "math/types.hpp"

namespace vgfc::sim {

// The true pen against the model's (cell::kPenLength_m, kPenWidth_m): a longer felt tip puts
// the body and the band that much higher above the tip; a wider body widens the band with it.
struct PenErrors {
  double length_m = 0.0;
  double width_m = 0.0;
};

// The radius of the felt tip's rounded end (the felt is 6 mm square): the sphere that touches
// the board (hal/sim/contact).
inline constexpr double kPenTipRadius_m = 0.003;

// Adds the pen as a body of `scene` at T_b_p (frame p: origin at the tip, z_p to the cap);
// returns the body's index.
int addPen(Scene* scene, const Pose& T_b_p, const PenErrors& errors = {});

}  // namespace vgfc::sim
