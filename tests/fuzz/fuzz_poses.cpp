// libFuzzer target: a dataset's poses.csv (io/dataset). Poses that are read write back
// (encodePosesCsv) to text that is read again as the same poses.
#include "fuzz_reader.hpp"
#include "io/dataset.hpp"

using namespace vgfc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<io::DatasetPose> poses;
  if (!fuzz::readsOrRefuses(fuzz::text(data, size), [&](const std::string& s) { poses = io::parsePosesCsv(s, fuzz::kName); }))
    return 0;
  const std::string csv = io::encodePosesCsv(poses);
  std::vector<io::DatasetPose> again;
  if (!fuzz::readsOrRefuses(csv, [&](const std::string& s) { again = io::parsePosesCsv(s, fuzz::kName); }) ||
      io::encodePosesCsv(again) != csv)
    __builtin_trap();
  return 0;
}
