// The firmware entry point (placeholder until the firmware issue lands).
#include <cstdio>

int main() {
  std::fprintf(stderr, "vgfc: not yet: the mission lands with the simulated cell\n");
  return 0;
}
