// libFuzzer target: board files (io/board_file, through the JSON front door), with the arm's
// own joint limits as the firmware reads them.
#include "fuzz_reader.hpp"
#include "io/board_file.hpp"
#include "robot/irb2000.hpp"

using namespace vgfc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const JointLimits limits = irb2000Limits();
  hal::BoardConfig config;
  std::string error;
  if (!io::parseBoardConfig(fuzz::text(data, size), fuzz::kName, limits, &config, &error)) fuzz::checkMessage(error);
  return 0;
}
