#include "hal/posix/fd_port.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

namespace vgfc::hal {

FdPort::~FdPort() { closeFds(); }

void FdPort::closeFds() {
  if (owns_fds_) {
    if (in_fd_ >= 0) ::close(in_fd_);
    if (out_fd_ >= 0 && out_fd_ != in_fd_) ::close(out_fd_);
  }
  in_fd_ = out_fd_ = -1;
}

int FdPort::read(unsigned char* buf, int max_bytes) {
  if (in_fd_ < 0) return -1;
  while (true) {
    const ssize_t r = ::read(in_fd_, buf, static_cast<std::size_t>(max_bytes));
    if (r > 0) return static_cast<int>(r);
    if (r == 0) return -1;  // end of file
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
    if (errno == EIO && eio_is_idle_) return 0;
    return -1;
  }
}

int FdPort::write(const unsigned char* buf, int n) {
  if (out_fd_ < 0) return -1;
  while (true) {
    const ssize_t w = ::write(out_fd_, buf, static_cast<std::size_t>(n));
    if (w >= 0) return static_cast<int>(w);
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
    if (errno == EIO && eio_is_idle_) return 0;
    return -1;
  }
}

StdioPort::StdioPort(int in_fd, int out_fd) {
  in_fd_ = in_fd;
  out_fd_ = out_fd;
  owns_fds_ = false;
  std::snprintf(name_, sizeof name_, "stdio");
  in_flags_ = fcntl(in_fd_, F_GETFL);
  out_flags_ = fcntl(out_fd_, F_GETFL);
  if (in_flags_ >= 0) fcntl(in_fd_, F_SETFL, in_flags_ | O_NONBLOCK);
  if (out_flags_ >= 0) fcntl(out_fd_, F_SETFL, out_flags_ | O_NONBLOCK);
}

StdioPort::~StdioPort() {
  if (in_flags_ >= 0) fcntl(in_fd_, F_SETFL, in_flags_);
  if (out_flags_ >= 0) fcntl(out_fd_, F_SETFL, out_flags_);
}

bool PtyPort::open(char* error, int n) {
  const int fd = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0 || grantpt(fd) != 0 || unlockpt(fd) != 0 || ptsname_r(fd, name_, sizeof name_) != 0) {
    std::snprintf(error, static_cast<std::size_t>(n), "console pty: %s", std::strerror(errno));
    if (fd >= 0) ::close(fd);
    return false;
  }
  termios t{};
  if (tcgetattr(fd, &t) == 0) {
    cfmakeraw(&t);
    tcsetattr(fd, TCSANOW, &t);
  }
  in_fd_ = out_fd_ = fd;
  eio_is_idle_ = true;
  return true;
}

namespace {
speed_t baudConstant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    default: return 0;
  }
}
}  // namespace

bool TermiosPort::open(const char* path, int baud, char* error, int n) {
  const speed_t speed = baudConstant(baud);
  if (speed == 0) {
    std::snprintf(error, static_cast<std::size_t>(n), "console serial port %s: unsupported baud rate %d", path, baud);
    return false;
  }
  const int fd = ::open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    std::snprintf(error, static_cast<std::size_t>(n), "console serial port %s: %s", path, std::strerror(errno));
    return false;
  }
  termios t{};
  if (tcgetattr(fd, &t) != 0) {
    std::snprintf(error, static_cast<std::size_t>(n), "console serial port %s: not a terminal (%s)", path,
                  std::strerror(errno));
    ::close(fd);
    return false;
  }
  cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  cfsetispeed(&t, speed);
  cfsetospeed(&t, speed);
  if (tcsetattr(fd, TCSANOW, &t) != 0) {
    std::snprintf(error, static_cast<std::size_t>(n), "console serial port %s: %s", path, std::strerror(errno));
    ::close(fd);
    return false;
  }
  in_fd_ = out_fd_ = fd;
  std::snprintf(name_, sizeof name_, "%s", path);
  return true;
}

}  // namespace vgfc::hal
