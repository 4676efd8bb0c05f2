// libFuzzer target: 8-bit PGM images (io/pgm). An image that is read has width x height pixels
// and writes back (encodePgm) to bytes that are read again as the same image.
#include "fuzz_reader.hpp"
#include "io/pgm.hpp"

using namespace vgfc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  io::PgmImage img;
  if (!fuzz::readsOrRefuses(fuzz::text(data, size), [&](const std::string& s) { img = io::parsePgm(s, fuzz::kName); }))
    return 0;
  if (img.width <= 0 || img.height <= 0 ||
      img.pixels.size() != static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height))
    __builtin_trap();
  io::PgmImage again;
  if (!fuzz::readsOrRefuses(io::encodePgm(img.view()), [&](const std::string& s) { again = io::parsePgm(s, fuzz::kName); }) ||
      again.width != img.width || again.height != img.height || again.pixels != img.pixels)
    __builtin_trap();
  return 0;
}
