// Opens the console's byte stream for a board: stdio, a new pty (its slave name is printed on
// stderr), or the board's serial device. Init only.
#pragma once

#include <optional>

#include "hal/posix/fd_port.hpp"

namespace vgfc::hal {

enum class ConsolePortKind { kStdio, kPty, kSerial };

class ConsolePorts {
 public:
  // Returns the port, or null with the reason in error.
  SerialPort* open(ConsolePortKind kind, const char* serial_path, int baud, char* error, int n);
  void close();

 private:
  std::optional<StdioPort> stdio_;
  std::optional<PtyPort> pty_;
  std::optional<TermiosPort> serial_;
};

}  // namespace vgfc::hal
