// The real board's clock: CLOCK_MONOTONIC, and clock_nanosleep to absolute deadlines
// (TIMER_ABSTIME), so periods do not drift with the time the loop body takes.
#pragma once

#include "hal/clock.hpp"

namespace vgfc::hal {

class MonotonicClock : public Clock {
 public:
  TimeNs now() override;
  void sleepUntil(TimeNs deadline_ns) override;
  bool simulated() const override { return false; }
};

}  // namespace vgfc::hal
