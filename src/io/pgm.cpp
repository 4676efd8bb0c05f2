#include "io/pgm.hpp"

#include <cctype>

#include "io/error.hpp"
#include "io/file.hpp"

namespace vgfc::io {

namespace {

// Skips whitespace and '#' comments; true if more bytes follow.
bool skipSpace(const std::string& b, std::size_t* pos) {
  while (*pos < b.size()) {
    const char c = b[*pos];
    if (c == '#') {
      while (*pos < b.size() && b[*pos] != '\n') ++*pos;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++*pos;
    } else {
      return true;
    }
  }
  return false;
}

int headerNumber(const std::string& b, std::size_t* pos, const std::string& name, const char* what) {
  if (!skipSpace(b, pos)) throw IoError(name + ": truncated PGM header (no " + what + ")");
  long v = 0;
  std::size_t digits = 0;
  while (*pos < b.size() && std::isdigit(static_cast<unsigned char>(b[*pos]))) {
    v = v * 10 + (b[*pos] - '0');
    ++*pos;
    if (++digits > 6) throw IoError(name + ": PGM " + what + " is too large");
  }
  if (digits == 0) throw IoError(name + ": malformed PGM header: expected the " + what + " as a number");
  return static_cast<int>(v);
}

}  // namespace

PgmImage parsePgm(const std::string& b, const std::string& name) {
  if (b.size() < 2 || b[0] != 'P' || b[1] != '5')
    throw IoError(name + ": not a binary PGM (expected magic 'P5'" +
                  (b.size() >= 2 ? ", found '" + b.substr(0, 2) + "')" : ", file too short)"));
  std::size_t pos = 2;
  PgmImage img;
  img.width = headerNumber(b, &pos, name, "width");
  img.height = headerNumber(b, &pos, name, "height");
  const int maxval = headerNumber(b, &pos, name, "maxval");
  if (img.width <= 0 || img.height <= 0) throw IoError(name + ": PGM width and height must be positive");
  if (maxval < 1 || maxval > 255)
    throw IoError(name + ": PGM maxval " + std::to_string(maxval) + " is not 8-bit (expected 1..255)");
  if (pos >= b.size() || !std::isspace(static_cast<unsigned char>(b[pos])))
    throw IoError(name + ": malformed PGM header: expected one whitespace byte before the pixels");
  ++pos;
  const std::size_t need = static_cast<std::size_t>(img.width) * img.height;
  if (b.size() - pos < need)
    throw IoError(name + ": truncated PGM: " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                  " needs " + std::to_string(need) + " pixel bytes, found " + std::to_string(b.size() - pos));
  img.pixels.assign(b.begin() + static_cast<std::ptrdiff_t>(pos), b.begin() + static_cast<std::ptrdiff_t>(pos + need));
  return img;
}

PgmImage readPgm(const std::string& path) { return parsePgm(readFile(path), path); }

std::string encodePgm(const GrayView& image) {
  std::string out = "P5\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
  out.reserve(out.size() + static_cast<std::size_t>(image.width) * image.height);
  for (int y = 0; y < image.height; ++y) out.append(reinterpret_cast<const char*>(image.row(y)), image.width);
  return out;
}

void writePgm(const std::string& path, const GrayView& image) { writeFileAtomic(path, encodePgm(image)); }

}  // namespace vgfc::io
