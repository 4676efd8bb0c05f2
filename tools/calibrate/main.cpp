// vgfc-calibrate DATASET -o calib.json: cameras and robot from a calibration dataset
// (docs/calibration.md). All the work is in tools/calibrate/command.
#include <iostream>

#include "base/guarded_main.hpp"
#include "tools/calibrate/command.hpp"

int main(int argc, char** argv) {
  return vgfc::guardedMain("vgfc-calibrate", [&] { return vgfc::calib::runCalibrateCommand(argc, argv, std::cout, std::cerr); });
}
