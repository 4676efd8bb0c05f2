// libFuzzer target: calib.json (io/calib_file). A calibration that is read passes its own check
// (calibrationProblem) and writes back (encodeCalibration) to text that is read again.
#include "fuzz_reader.hpp"
#include "io/calib_file.hpp"

using namespace vgfc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  io::CalibrationFile c;
  if (!fuzz::readsOrRefuses(fuzz::text(data, size), [&](const std::string& t) { c = io::parseCalibration(t, fuzz::kName); }))
    return 0;
  if (!io::calibrationProblem(c).empty()) __builtin_trap();
  const std::string again = io::encodeCalibration(c);
  if (!fuzz::readsOrRefuses(again, [](const std::string& t) { io::parseCalibration(t, fuzz::kName); })) __builtin_trap();
  return 0;
}
