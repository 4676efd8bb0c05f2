#include "hal/posix/posix_platform.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

namespace vgfc::hal {
namespace {
// Touch a stack region so its pages are resident before the loop needs them.
__attribute__((noinline)) void prefaultStack() {
  volatile unsigned char stack[64 * 1024];
  for (std::size_t i = 0; i < sizeof stack; i += 4096) stack[i] = 0;
}
}  // namespace

bool hasRealtimeKernel() {
  std::FILE* f = std::fopen("/sys/kernel/realtime", "r");
  if (f == nullptr) return false;
  int v = 0;
  const bool ok = std::fscanf(f, "%d", &v) == 1 && v == 1;
  std::fclose(f);
  return ok;
}

RealtimeResult PosixPlatform::lockMemory() {
  RealtimeResult r;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    std::snprintf(r.message, sizeof r.message, "mlockall(MCL_CURRENT | MCL_FUTURE) refused: %s%s",
                  std::strerror(errno), errno == EPERM || errno == ENOMEM ? " (needs root or a memlock limit)" : "");
    return r;
  }
  prefaultStack();
  r.granted = true;
  std::snprintf(r.message, sizeof r.message, "memory locked");
  return r;
}

RealtimeResult PosixPlatform::makeThreadRealtime(int priority) {
  RealtimeResult r;
  sched_param p{};
  p.sched_priority = priority;
  const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
  if (e != 0) {
    std::snprintf(r.message, sizeof r.message, "SCHED_FIFO priority %d refused: %s", priority, std::strerror(e));
    return r;
  }
  r.granted = true;
  std::snprintf(r.message, sizeof r.message, "SCHED_FIFO priority %d%s", priority,
                hasRealtimeKernel() ? " on a PREEMPT_RT kernel" : " (the kernel is not PREEMPT_RT)");
  return r;
}

}  // namespace vgfc::hal
