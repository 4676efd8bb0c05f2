// Whole-file reads and atomic writes: a file is written to a temporary beside it, flushed to
// disk and renamed over the target, so a reader sees the old file or the new one, never half
// of one. Init-time and host code (allocates, blocks).
#pragma once

#include <string>

namespace vgfc::io {

// The file's bytes; IoError naming the path if it cannot be read.
std::string readFile(const std::string& path);

// Writes `bytes` to `path` atomically (temp file + fsync + rename); IoError naming the path on
// failure, with the temporary removed.
void writeFileAtomic(const std::string& path, const std::string& bytes);

}  // namespace vgfc::io
