// vgfc-camera: camera bring-up for commissioning (docs/hal.md, "Bringing up a camera").
//   vgfc-camera --list                      every camera of every backend built in
//   vgfc-camera CAMERA --frames N [...]     grabs N frames through the same hal::Camera code the
//                                           firmware runs, reports rate, jitter and drops, and
//                                           with --out DIR writes them as vgfc --record
//                                           does, as camera 1 (io/frame_sequence.hpp)
// The grab loop does what the control loop does with a camera (grab() without blocking,
// release()) and keeps the frames in memory allocated before it starts, so that the
// allocations it counts are the loop's own. Exit 0 when every frame came; 1 when the camera
// failed during the grab (the frames that came are still written); 2 for a bad command line
// or settings; 3 when the camera is absent or refused (or --list finds none).
#pragma once

#include <ostream>

namespace vgfc::tools {

int runCameraCommand(int argc, const char* const* argv, std::ostream& out, std::ostream& log);

}  // namespace vgfc::tools
