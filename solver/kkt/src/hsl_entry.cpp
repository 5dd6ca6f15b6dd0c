// libhsl.so: the Fortran entry points of MA27 that Ipopt 3.11's linear-solver loader resolves
// (ma27id_, ma27ad_, ma27bd_, ma27cd_), implemented by armplan's own LDL' (ldl.hpp), and
// armplan_kkt_set_deadline, which armplan's planner finds with dlsym (Ipopt never calls it). Only
// these five symbols are exported (everything else is built with hidden visibility). They are never
// called from inside the library: libipopt exports loader stubs with the same names, and a call
// by name could bind to those.
#include "armplan/kkt/ldl.hpp"

#define ARMPLAN_HSL_EXPORT extern "C" __attribute__((visibility("default")))

ARMPLAN_HSL_EXPORT void ma27id_(int* icntl, double* cntl) { armplan::kkt::ma27_defaults(icntl, cntl); }

ARMPLAN_HSL_EXPORT void ma27ad_(int* n, int* nz, const int* irn, const int* jcn, int* /*iw*/, int* /*liw*/,
                                int* ikeep, int* /*iw1*/, int* nsteps, int* iflag, int* /*icntl*/, double* cntl,
                                int* info, double* ops) {
  armplan::kkt::ma27_analyse(*n, *nz, irn, jcn, ikeep, nsteps, *iflag, cntl, info, ops);
}

ARMPLAN_HSL_EXPORT void ma27bd_(int* n, int* nz, const int* irn, const int* jcn, double* a, int* la, int* iw,
                                int* liw, int* ikeep, int* /*nsteps*/, int* maxfrt, int* /*iw1*/, int* /*icntl*/,
                                double* cntl, int* info) {
#ifdef ARMPLAN_KKT_FAIL_EVERY_FACTORISATION
  // The test build (libhsl.so in lib-failing/): every factorisation fails fatally, so that the
  // planner's fallback to MUMPS is exercised end to end through a real Ipopt.
  (void)n, (void)nz, (void)irn, (void)jcn, (void)a, (void)la, (void)iw, (void)liw, (void)ikeep, (void)maxfrt,
      (void)cntl;
  for (int i = 0; i < 20; ++i) info[i] = 0;
  info[0] = -10;
#else
  armplan::kkt::ma27_factor(*n, *nz, irn, jcn, a, *la, iw, *liw, ikeep, maxfrt, cntl, info);
#endif
}

ARMPLAN_HSL_EXPORT void ma27cd_(int* n, double* a, int* la, int* iw, int* liw, double* /*w*/, int* /*maxfrt*/,
                                double* rhs, int* /*iw1*/, int* /*nsteps*/, int* /*icntl*/, double* /*cntl*/) {
  armplan::kkt::ma27_solve(*n, a, *la, iw, *liw, rhs);
}

// The calling thread's factorisations stop once std::chrono::steady_clock passes `steady_clock_ns`
// (0: never), failing with INFO(1) = -11: a plan's time limit holds inside a long factorisation.
ARMPLAN_HSL_EXPORT void armplan_kkt_set_deadline(long long steady_clock_ns) {
  armplan::kkt::set_factor_deadline(steady_clock_ns);
}
