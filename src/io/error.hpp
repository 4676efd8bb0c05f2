// The error of every reader and writer in src/io: the message names the file (and the line or
// the JSON key) and says what was expected. Init-time code only.
#pragma once

#include <stdexcept>

namespace vgfc::io {

struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace vgfc::io
