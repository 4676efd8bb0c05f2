// The run directory (--out DIR): one run's telemetry.csv, fault_records.csv and summary.json.
// A run claims it before anything is written: a lock (DIR/vgfc.lock, flock, holding the pid)
// keeps a second process out, and a directory that holds an earlier run is refused unless
// --force, which empties it first, so that no stale file sits beside a new summary. Init code
// (allocates, blocks).
#pragma once

#include <string>

namespace vgfc::firmware {

class RunDirectory {
 public:
  static constexpr const char* kLockName = "vgfc.lock";

  RunDirectory() = default;
  ~RunDirectory();  // releases the lock and removes the lock file
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  // Creates dir if missing and locks it. False, with a message naming the directory (and the
  // pid of the process that holds it, or the files of the earlier run), if another process
  // holds it or it is not empty and force is false; with force, its contents are removed.
  bool claim(const std::string& dir, bool force, std::string* error);

  // For a run refused after the claim, before its loop (a bad board or calibration file, a
  // device missing): DIR/summary.json with `ok: false`, `outcome: "refused"`, the exit code and
  // the fault (`bad_input` or `device_missing`, its detail the message naming the file and the
  // reason), written atomically. Nothing when the directory was not claimed; a failed write is
  // said on stderr (the exit code stays the refusal's).
  void writeRefusal(const char* board, int exit_code, const std::string& message) const;

 private:
  std::string dir_;
  std::string lock_path_;
  int fd_ = -1;
};

}  // namespace vgfc::firmware
