// hal/posix: monotonic clock, serial port, pty and stdio (the firmware issue fills it in).
namespace vgfc::hal::posix {}
