// vgfc-calibrate DATASET -o calib.json: the stereo rig from a calibration dataset (DESIGN 7.4,
// docs/calibration.md). All the work is in src/calib/calibrate_command.
#include <iostream>

#include "calib/calibrate_command.hpp"

int main(int argc, char** argv) { return vgfc::calib::runCalibrateCommand(argc, argv, std::cerr); }
