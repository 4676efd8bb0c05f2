# The Lund cell: ABB IRB 2000 drives on SocketCAN, JR3 PCI, two IIDC cameras via libdc1394.
BOARD_HAL := posix
BOARD_LDLIBS := -ldc1394
