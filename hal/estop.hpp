// The emergency-stop line (on the Lund cell it also releases the pneumatic tool lock). trip()
// must work from the loop at any time: non-blocking, idempotent, and it latches until reset().
#pragma once

namespace vgfc::hal {

class EStop {
 public:
  virtual ~EStop() = default;
  virtual void trip() = 0;
  virtual bool tripped() const = 0;
  // Re-arms the line; returns false if the hardware refuses (e.g. the button is still pressed).
  virtual bool reset() = 0;
};

}  // namespace vgfc::hal
