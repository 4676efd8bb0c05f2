// hal::ForceSensor over a JR3 channel: reads the chosen filter channel every tick, decodes it
// (jr3_decode.hpp) and stamps it with the board's clock (the receiver has no timestamp; at
// 8 kHz the DSP value is at most 125 us old). Sensor error bits make a read kSensorError.
#pragma once

#include "hal/force_sensor.hpp"
#include "hal/jr3/jr3_device.hpp"

namespace vgfc::hal {

class Jr3ForceSensor : public ForceSensor {
 public:
  Jr3ForceSensor(Jr3Device* device, Clock* clock, const Jr3Calibration& calibration, int filter_channel);

  ForceStatus read(WrenchSample* out) override;
  bool tare() override { return device_->zeroOffsets(); }
  bool setFilter(int channel) override;
  int filter() const override { return filter_; }

  const Jr3Calibration& calibration() const { return cal_; }
  const Jr3Raw& lastRaw() const { return raw_; }

 private:
  Jr3Device* device_;
  Clock* clock_;
  Jr3Calibration cal_;
  int filter_;
  Jr3Raw raw_;
  std::uint32_t sequence_ = 0;
};

}  // namespace vgfc::hal
