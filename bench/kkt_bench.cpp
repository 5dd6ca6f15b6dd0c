// armplan_kkt_bench: armplan's LDL' on the shooting KKT matrix with R inequality rows per stage
// (tests/kkt/inequality_kkt.hpp: K = 26 stages, each row with its slack and multiplier as in
// Ipopt's augmented system, two active rows per stage). The analysis' order (leaf chains) must
// keep the factorisation linear in the rows: the time per row (counter per_row) constant in R.
// The same matrices in reverse Cuthill-McKee order for comparison (R <= 100: at R = 1000 its front
// is ~2000 and one factorisation takes minutes).
// Figures (solver/kkt/README.md): the medians of
//   armplan_kkt_bench --benchmark_repetitions=15 --benchmark_min_time=0.2
//                     --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "armplan/kkt/ldl.hpp"
#include "kkt/inequality_kkt.hpp"

namespace armplan::kkt {
namespace {

constexpr int kStages = 26;

void factorise(benchmark::State& state, bool leaf_chains, bool all_active = false) {
  const int rows = static_cast<int>(state.range(0));
  const testing::InequalityKkt k =
      all_active ? testing::inequality_kkt(kStages, rows, 7, 4.0, rows) : testing::inequality_kkt(kStages, rows, 7);
  const Coordinates pattern{k.n, k.nz(), k.irn.data(), k.jcn.data(), 1};
  const std::vector<int> order = leaf_chains ? elimination_order(pattern) : rcm_order(pattern);
  const SymbolicEstimate est = estimate(pattern, order);
  // As Ipopt's repeated factorisations of one pattern run (ma27.cpp's cache): the assembly once,
  // the workspace and the factor's arrays kept.
  Assembly assembly;
  prepare_assembly(pattern, order, assembly);
  FactorWorkspace workspace;
  LdlOptions options;
  options.front_hint = est.max_front;
  std::vector<double> reals(static_cast<size_t>(4 * est.reals + 1024));
  std::vector<int> ints(static_cast<size_t>(4 * est.ints + 1024));
  FactorStats stats;
  for (auto _ : state) {
    const FactorSize size = factorize_assembled(assembly, k.val.data(), options, reals.data(),
                                                static_cast<std::int64_t>(reals.size()), ints.data(),
                                                static_cast<std::int64_t>(ints.size()), stats, workspace);
    if (!size.fits) {
      state.SkipWithError("factor arrays too small");
      break;
    }
    benchmark::DoNotOptimize(reals.data());
  }
  state.counters["N"] = k.n;
  state.counters["front"] = est.max_front;           // the analysis' (symbolic) front
  state.counters["front_factorised"] = stats.max_front;  // with delayed pivots
  state.counters["delayed"] = stats.delayed;
  state.counters["per_row"] = benchmark::Counter(static_cast<double>(kStages) * rows,
                                                 benchmark::Counter::kIsIterationInvariantRate |
                                                     benchmark::Counter::kInvert);
}

void BM_LeafChains(benchmark::State& state) { factorise(state, true); }
BENCHMARK(BM_LeafChains)->Name("kkt/factorise_rows_per_stage")->Arg(10)->Arg(100)->Arg(1000)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// Every row active (Sigma_s in [1, 1e4]): as in the barrier's middle iterations of the seed, where
// half a stage's rows or more fail the 1x1 test after their slack and wait, delayed, for the x
// they touch; the front grows with the rows, and most of the work is re-testing those pivots.
void BM_ActiveRows(benchmark::State& state) { factorise(state, true, true); }
BENCHMARK(BM_ActiveRows)->Name("kkt/factorise_active_rows_per_stage")->Arg(10)->Arg(50)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Rcm(benchmark::State& state) { factorise(state, false); }
BENCHMARK(BM_Rcm)->Name("kkt/factorise_rows_per_stage_rcm")->Arg(10)->Arg(100)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace armplan::kkt

BENCHMARK_MAIN();
