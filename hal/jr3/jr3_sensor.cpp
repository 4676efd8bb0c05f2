#include "hal/jr3/jr3_sensor.hpp"

namespace vgfc::hal {

Jr3ForceSensor::Jr3ForceSensor(Jr3Device* device, Clock* clock, const Jr3Calibration& calibration,
                               int filter_channel)
    : device_(device), clock_(clock), cal_(calibration), filter_(filter_channel) {}

bool Jr3ForceSensor::setFilter(int channel) {
  if (channel < 0 || channel >= kJr3FilterCount) return false;
  filter_ = channel;
  return true;
}

ForceStatus Jr3ForceSensor::read(WrenchSample* out) {
  if (!device_->readFilter(filter_, &raw_)) return ForceStatus::kDeviceError;
  const Jr3Wrench w = decodeJr3(raw_, cal_);
  out->force_n = w.force_n;
  out->torque_nm = w.torque_nm;
  out->saturated_mask = w.saturated_mask;
  out->over_range_mask = w.over_range_mask;
  out->error_word = raw_.error_word;
  out->stamp_ns = clock_->now();
  out->sequence = ++sequence_;
  return w.sensor_error ? ForceStatus::kSensorError : ForceStatus::kOk;
}

}  // namespace vgfc::hal
