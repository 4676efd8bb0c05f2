// Benchmarks of src/calib: step 3 (2.8) of the calibration for 8 views x 2 cameras x 48 corners
// on the thesis rig at sigma = 0.1 px, from the steps 1-2 estimate (target < 50 ms, one core),
// with the default solver and with Eigen's MINPACK port for comparison.
#include <benchmark/benchmark.h>

#include "calib/system.hpp"
#include "calib/thesis_rig.hpp"

namespace {
using namespace vgfc::calib;

struct Step3Data {
  SystemObservations obs;
  SystemParameters start;
  Step3Data() {
    std::mt19937 rng(1);
    obs = virtualObservations(thesisRig(), thesisStudyPoses(), thesisTarget(), 0.1, rng);
    start = initialiseSystem(obs, thesisOptions()).params;
  }
};

const Step3Data& data() {
  static const Step3Data d;
  return d;
}

void runStep3(benchmark::State& state, LeastSquaresSolver solver) {
  const Step3Data& d = data();
  SystemOptions o = thesisOptions();
  o.solver = solver;
  int iterations = 0;
  for (auto _ : state) {
    const SystemCalibration c = optimiseSystem(d.obs, d.start, o);
    iterations = c.iterations;
    benchmark::DoNotOptimize(c.rms_px);
  }
  state.counters["lm_iterations"] = iterations;
}

void BM_CalibrateSystem(benchmark::State& state) { runStep3(state, LeastSquaresSolver::kNormalEquations); }
BENCHMARK(BM_CalibrateSystem)->Unit(benchmark::kMillisecond);

void BM_CalibrateSystemEigenMinpack(benchmark::State& state) { runStep3(state, LeastSquaresSolver::kEigenMinpack); }
BENCHMARK(BM_CalibrateSystemEigenMinpack)->Unit(benchmark::kMillisecond);

void BM_CalibrateSystemSteps123(benchmark::State& state) {
  const Step3Data& d = data();
  for (auto _ : state) benchmark::DoNotOptimize(calibrateSystem(d.obs, thesisOptions()).final.rms_px);
}
BENCHMARK(BM_CalibrateSystemSteps123)->Unit(benchmark::kMillisecond);
}  // namespace
