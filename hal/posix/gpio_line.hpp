// Digital outputs through the Linux GPIO character device (/dev/gpiochipN, uapi v2): the
// emergency-stop line and the gripper valve of the real cell. The e-stop line is held active
// ("run permitted") while the controller is healthy; trip() drops it, which opens the safety
// relay and releases the pneumatic tool lock; it stays dropped until reset().
#pragma once

#include "hal/estop.hpp"
#include "hal/gripper.hpp"

namespace vgfc::hal {

class GpioLine {
 public:
  GpioLine() = default;
  ~GpioLine();
  GpioLine(const GpioLine&) = delete;
  GpioLine& operator=(const GpioLine&) = delete;

  // Init only: requests one output line, initially at `initial_active`.
  bool open(const char* chip, unsigned line, bool active_low, bool initial_active, const char* consumer,
            char* error, int n);
  bool set(bool active);
  bool isOpen() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

class GpioEStop : public EStop {
 public:
  explicit GpioEStop(GpioLine* line) : line_(line) {}
  void trip() override;
  bool tripped() const override { return tripped_; }
  bool reset() override;

 private:
  GpioLine* line_;
  bool tripped_ = false;
};

class GpioGripper : public Gripper {
 public:
  explicit GpioGripper(GpioLine* line) : line_(line) {}
  bool setClosed(bool closed) override;
  bool closed() const override { return closed_; }

 private:
  GpioLine* line_;
  bool closed_ = false;
};

}  // namespace vgfc::hal
