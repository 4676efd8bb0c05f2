#include "hal/null/null_hal.hpp"

#include <cmath>
#include <cstdio>

#include "hal/null/stepped_clock.hpp"

namespace vgfc::hal {

void NullJoints::read(JointState* state) {
  state->q_rad = q_;
  state->qd_rad_s = qd_;
  state->fresh_mask = 0x3f;
}

bool NullJoints::command(const Joints& q_rad) {
  if (!q_rad.allFinite()) return false;
  if (power_ == JointPower::kEnabled) q_ = q_rad;
  return true;
}

ForceStatus NullForceSensor::read(WrenchSample* out) {
  *out = WrenchSample{};
  out->stamp_ns = clock_ != nullptr ? clock_->now() : 0;
  out->sequence = ++sequence_;
  return ForceStatus::kOk;
}

bool NullForceSensor::setFilter(int channel) {
  if (channel < 0 || channel > 6) return false;
  filter_ = channel;
  return true;
}

RealtimeResult NullPlatform::lockMemory() {
  RealtimeResult r;
  std::snprintf(r.message, sizeof r.message, "this board has no real-time setup");
  return r;
}

RealtimeResult NullPlatform::makeThreadRealtime(int) { return lockMemory(); }

RealtimeResult NullPlatform::pinThread(std::uint64_t) { return lockMemory(); }

void NullPlatform::report(RealtimeReport* out) const { *out = RealtimeReport{}; }

void SteppedClock::setPacing(Clock* wall) {
  wall_ = wall;
  if (wall_ != nullptr) wall_start_ = wall_->now() - (tickNs() - start_);
}

void SteppedClock::sleepUntil(TimeNs deadline_ns) {
  if (deadline_ns <= tickNs()) return;
  if (world_ != nullptr) world_->advanceTo(deadline_ns);
  now_.store(deadline_ns, std::memory_order_relaxed);
  if (wall_ != nullptr) wall_->sleepUntil(wall_start_ + (deadline_ns - start_));
}

}  // namespace vgfc::hal
