// The sim board's scripted console (the scene's console_script, docs/simulator.md): an operator
// who types each line when the run's simulated clock reaches its time, so that console traffic
// can go with a lockstep run as fast as the machine goes (a person at a real console paces the
// run to the wall clock instead). The replies go to stdout, as the stdio console's do. Once the
// last line has been read the port reports itself closed, as stdio does at the end of its
// input, so the run ends with its mission. The console reads it in the service thread.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "hal/null/stepped_clock.hpp"
#include "hal/serial.hpp"
#include "hal/sim/scene.hpp"

namespace vgfc::sim {

class ScriptedConsole : public hal::SerialPort {
 public:
  // `clock` is the board's lockstep clock; the script's times count from its time now.
  ScriptedConsole(const hal::SteppedClock* clock, std::vector<CellScene::ConsoleLine> script);

  int read(unsigned char* buf, int max_bytes) override;
  int write(const unsigned char* buf, int n) override;
  const char* name() const override { return "console_script"; }

  std::size_t linesTyped() const { return next_; }

 private:
  const hal::SteppedClock* clock_;
  hal::TimeNs start_ns_;
  std::vector<CellScene::ConsoleLine> script_;
  std::size_t next_ = 0;      // the line being typed
  std::size_t offset_ = 0;    // its characters already typed
};

}  // namespace vgfc::sim
