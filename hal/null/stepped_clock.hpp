// Simulated time for lockstep boards (docs/architecture.md): time moves only when the loop sleeps, and
// then exactly to the deadline, after the world (if any) has been advanced to it. So between
// two control ticks the world advances by one tick, a run is deterministic, and it runs as fast
// as the CPU allows; with a pacing clock (--realtime) each step also waits for the wall clock.
#pragma once

#include <atomic>

#include "hal/clock.hpp"

namespace vgfc::hal {

// Whatever a simulated board moves forward in time (the simulated cell, fake devices).
class World {
 public:
  virtual ~World() = default;
  // Advance the world from its present time to t_ns (> the previous call's).
  virtual void advanceTo(TimeNs t_ns) = 0;
};

class SteppedClock : public Clock {
 public:
  explicit SteppedClock(TimeNs start_ns = 0) : now_(start_ns), start_(start_ns) {}
  void setWorld(World* world) { world_ = world; }
  // Pace simulated time to this wall clock (null: as fast as possible).
  void setPacing(Clock* wall);

  TimeNs now() override { return tickNs(); }
  // The time of the loop's present tick, from any thread (the sim's scripted console reads it
  // in the service thread).
  TimeNs tickNs() const { return now_.load(std::memory_order_relaxed); }
  void sleepUntil(TimeNs deadline_ns) override;
  bool simulated() const override { return true; }

 private:
  std::atomic<TimeNs> now_;  // written by the loop's thread only
  TimeNs start_;
  World* world_ = nullptr;
  Clock* wall_ = nullptr;
  TimeNs wall_start_ = 0;
};

}  // namespace vgfc::hal
