// Real-time setup on Linux (docs/hardware.md 5): mlockall(MCL_CURRENT | MCL_FUTURE) with a
// prefaulted stack, and SCHED_FIFO for the calling thread. Refusals come back as messages
// naming the call and errno (and whether the kernel is PREEMPT_RT, /sys/kernel/realtime).
#pragma once

#include "hal/platform.hpp"

namespace vgfc::hal {

class PosixPlatform : public Platform {
 public:
  RealtimeResult lockMemory() override;
  RealtimeResult makeThreadRealtime(int priority) override;
};

// True when /sys/kernel/realtime reads 1 (a PREEMPT_RT kernel).
bool hasRealtimeKernel();

}  // namespace vgfc::hal
