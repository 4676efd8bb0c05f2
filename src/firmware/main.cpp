// The firmware entry point: the board linked into this binary (board/<name>/) runs it.
#include "firmware/board_api.hpp"
#include "firmware/run.hpp"

int main(int argc, char** argv) { return vgfc::firmware::runFirmware(argc, argv, vgfc::board::ops()); }
