#include "hal/sim/scripted_console.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <utility>

namespace vgfc::sim {

ScriptedConsole::ScriptedConsole(const hal::SteppedClock* clock, std::vector<CellScene::ConsoleLine> script)
    : clock_(clock), start_ns_(clock->tickNs()), script_(std::move(script)) {}

int ScriptedConsole::read(unsigned char* buf, int max_bytes) {
  if (next_ >= script_.size()) return -1;  // the operator has left
  const CellScene::ConsoleLine& l = script_[next_];
  const auto due_ns = static_cast<hal::TimeNs>(std::llround(l.t_s * 1e9));
  if (clock_->tickNs() - start_ns_ < due_ns) return 0;
  // The line and its Enter, as much as fits.
  const std::size_t total = l.line.size() + 1;
  int n = 0;
  while (n < max_bytes && offset_ < total) {
    buf[n++] = static_cast<unsigned char>(offset_ < l.line.size() ? l.line[offset_] : '\n');
    ++offset_;
  }
  if (offset_ == total) {
    ++next_;
    offset_ = 0;
  }
  return n;
}

int ScriptedConsole::write(const unsigned char* buf, int n) {
  int done = 0;
  while (done < n) {
    const ssize_t w = ::write(STDOUT_FILENO, buf + done, static_cast<std::size_t>(n - done));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return done > 0 ? done : -1;
    done += static_cast<int>(w);
  }
  return done;
}

}  // namespace vgfc::sim
