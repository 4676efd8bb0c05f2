#include "hal/posix/console_ports.hpp"

#include <cstdio>

namespace vgfc::hal {

SerialPort* ConsolePorts::open(ConsolePortKind kind, const char* serial_path, int baud, char* error, int n) {
  switch (kind) {
    case ConsolePortKind::kStdio:
      stdio_.emplace(0, 1);
      return &*stdio_;
    case ConsolePortKind::kPty:
      pty_.emplace();
      if (!pty_->open(error, n)) {
        pty_.reset();
        return nullptr;
      }
      std::fprintf(stderr, "vgfc: console on %s\n", pty_->slaveName());
      return &*pty_;
    case ConsolePortKind::kSerial:
      if (serial_path == nullptr || serial_path[0] == '\0') {
        std::snprintf(error, static_cast<std::size_t>(n), "console: the board file names no serial port (console_serial)");
        return nullptr;
      }
      serial_.emplace();
      if (!serial_->open(serial_path, baud, error, n)) {
        serial_.reset();
        return nullptr;
      }
      return &*serial_;
  }
  return nullptr;
}

void ConsolePorts::close() {
  stdio_.reset();
  pty_.reset();
  serial_.reset();
}

}  // namespace vgfc::hal
