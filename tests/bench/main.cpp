// The one benchmark binary: every tests/bench/*.cpp registers its benchmarks here.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
