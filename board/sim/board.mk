# The simulated cell (default board): the world runs in the controller's process, behind the
# same HAL as the real cell. BOARD_HAL lists the hal/ folders this board is built from.
BOARD_HAL := posix
BOARD_LDLIBS :=
