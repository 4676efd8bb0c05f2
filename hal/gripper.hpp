// The pneumatic gripper: open or close, and what it was last told.
#pragma once

namespace vgfc::hal {

class Gripper {
 public:
  virtual ~Gripper() = default;
  // Returns false if the valve could not be switched.
  virtual bool setClosed(bool closed) = 0;
  virtual bool closed() const = 0;
};

}  // namespace vgfc::hal
