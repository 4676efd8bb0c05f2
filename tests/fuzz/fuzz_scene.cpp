// libFuzzer target: scene files (hal/sim/scene, through the JSON front door), read over the
// defaults as the sim board reads them. A scene that parses writes back (sceneToJson) to text
// that parses again to the same text.
#include "fuzz_reader.hpp"
#include "hal/sim/scene.hpp"

using namespace vgfc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const sim::CellScene defaults = sim::defaultScene();
  sim::CellScene scene = defaults;
  std::string error;
  if (!sim::parseScene(fuzz::text(data, size), fuzz::kName, &scene, &error)) {
    fuzz::checkMessage(error);
    return 0;
  }
  const std::string json = sceneToJson(scene);
  sim::CellScene again = defaults;
  if (!sim::parseScene(json, fuzz::kName, &again, &error) || sceneToJson(again) != json) __builtin_trap();
  return 0;
}
