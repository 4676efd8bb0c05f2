// What every file reader under fuzzing promises (the JSON front door's contract, src/io): any
// bytes are either read or refused with an IoError (or a false and a message) that names the
// file and stays short; no other exception, no crash, no undefined behaviour (ASan, UBSan).
// A libFuzzer target includes this and defines its reader's checks in LLVMFuzzerTestOneInput.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "io/error.hpp"

namespace vgfc::fuzz {

// The name the readers are given: their messages must carry it.
inline const std::string kName = "fuzzed.input";
// A message names the input and is bounded (describe() keeps values to about 40 characters; a
// key path is at most 16 levels deep).
inline void checkMessage(const std::string& message) {
  if (message.find(kName) == std::string::npos || message.size() > 2048) __builtin_trap();
}

// Runs read(text); an IoError is a refusal (its message checked); any other exception ends the
// process (libFuzzer reports it). True when the text was read.
template <class Read>
bool readsOrRefuses(const std::string& text, Read&& read) {
  try {
    read(text);
    return true;
  } catch (const io::IoError& e) {
    checkMessage(e.what());
    return false;
  }
}

inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace vgfc::fuzz
