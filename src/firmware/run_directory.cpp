#include "firmware/run_directory.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/file.h>
#include <unistd.h>
#include <vector>

#include <nlohmann/json.hpp>

#include "firmware/exit_codes.hpp"
#include "io/error.hpp"
#include "io/file.hpp"

namespace vgfc::firmware {

namespace fs = std::filesystem;

RunDirectory::~RunDirectory() {
  if (fd_ < 0) return;
  ::unlink(lock_path_.c_str());
  ::close(fd_);  // and with it the lock
}

bool RunDirectory::claim(const std::string& dir, bool force, std::string* error) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) {
    *error = "--out " + dir + ": cannot create the output directory (" + (ec ? ec.message() : "not a directory") + ")";
    return false;
  }
  lock_path_ = dir + "/" + kLockName;
  fd_ = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    *error = "--out " + dir + ": cannot create " + lock_path_ + " (" + std::strerror(errno) + ")";
    return false;
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {};
    const ssize_t n = ::pread(fd_, pid, sizeof pid - 1, 0);
    std::string holder = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : std::string("?");
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    ::close(fd_);
    fd_ = -1;
    *error = "--out " + dir + ": in use by another run (process " + holder + ", " + lock_path_ + ")";
    return false;
  }
  // The earlier run's files (a lock file left by a killed run is not one of them).
  std::vector<std::string> found;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (e.path().filename() == kLockName) continue;
    if (force) {
      fs::remove_all(e.path(), ec);
      if (ec) {
        *error = "--out " + dir + " --force: cannot remove " + e.path().string() + " (" + ec.message() + ")";
        return false;
      }
      continue;
    }
    found.push_back(e.path().filename().string());
  }
  if (!found.empty()) {
    std::sort(found.begin(), found.end());
    std::string names;
    for (std::size_t i = 0; i < found.size() && i < 4; ++i) names += (i ? ", " : "") + found[i];
    *error = "--out " + dir + ": holds an earlier run (" + names + (found.size() > 4 ? ", ..." : "") +
             "): name a new directory, or add --force to empty it";
    ::unlink(lock_path_.c_str());  // the directory is left as it was
    ::close(fd_);
    fd_ = -1;
    return false;
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    *error = "--out " + dir + ": cannot write " + lock_path_ + " (" + std::strerror(errno) + ")";
    return false;
  }
  dir_ = dir;
  return true;
}

void RunDirectory::writeRefusal(const char* board, int exit_code, const std::string& message) const {
  if (fd_ < 0 || dir_.empty()) return;  // claimed: never an earlier run's or another's directory
  nlohmann::json s;
  s["ok"] = false;
  s["board"] = board;
  s["outcome"] = "refused";
  s["exit_code"] = exit_code;
  s["fault"] = {{"kind", exit_code == kExitDeviceMissing ? "device_missing" : "bad_input"}, {"detail", message}};
  try {
    io::writeFileAtomic(dir_ + "/summary.json", s.dump(2) + "\n");
  } catch (const io::IoError& e) {
    std::fprintf(stderr, "vgfc: %s\n", e.what());
  }
}

}  // namespace vgfc::firmware
