// libFuzzer target: a dataset's target.json (io/dataset). A target that is read writes back
// (encodeTargetJson) to text that is read again as the same target.
#include "fuzz_reader.hpp"
#include "io/dataset.hpp"

using namespace vgfc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  calib::ChessboardTarget t;
  if (!fuzz::readsOrRefuses(fuzz::text(data, size), [&](const std::string& s) { t = io::parseTargetJson(s, fuzz::kName); }))
    return 0;
  const std::string json = io::encodeTargetJson(t);
  calib::ChessboardTarget again;
  if (!fuzz::readsOrRefuses(json, [&](const std::string& s) { again = io::parseTargetJson(s, fuzz::kName); }) ||
      io::encodeTargetJson(again) != json)
    __builtin_trap();
  return 0;
}
