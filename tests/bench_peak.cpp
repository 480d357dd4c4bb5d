// make bench's first line: the most FP64 arithmetic one core can do of the kind the programs do,
// the ceiling against which tests/bench.sh prints each timing's GFLOP/s as a fraction.
//
// Why this is the right ceiling: a layer's arithmetic is a multiply and then an add per weight,
// two instructions (the build never fuses them into an FMA: -ffp-contract=off), in the vectors
// of the loops the compiler vectorizes at the build's width, on one thread. So the kernel does
// exactly that: separate multiplies and adds, half and half, compiled with the programs' flags
// (the Makefile's PROGRAM_FLAGS), so that it gets the same vector width. It waits on no memory (its
// values stay in registers), and it runs enough independent chains (each value multiplied, then
// added to, again and again) that a multiply or add never waits for the one before it: what it
// reaches is the core's rate of issuing them. An FMA build or several cores could do more; the
// programs use neither.
#include <algorithm>
#include <chrono>
#include <cstdio>

namespace {
// The widest vectors of the build's instruction set, from the compiler's macros (as ppo.hpp's
// vector_lanes, Appendix E, which sizes the layer kernels; this file needs only the standard
// library, and names the scalar case, which ppo.hpp has no use for). The compiler may still choose
// narrower ones (-mprefer-vector-width), or none, for this loop as for the layers' loops:
// `objdump -d build/bench_peak` shows the instructions (ymm registers are 256-bit, xmm 128-bit).
#if defined(__AVX512F__)
constexpr int vector_bits = 512;
#elif defined(__AVX__)
constexpr int vector_bits = 256;
#elif defined(__SSE2__) || defined(__ARM_NEON) || defined(__wasm_simd128__)
constexpr int vector_bits = 128;
#else
constexpr int vector_bits = 64;  // scalar: one double at a time
#endif
constexpr int lanes = vector_bits / 64;
// Independent chains, each one vector of lanes doubles: a multiply and an add take a few cycles
// each, and a core issues a few of them per cycle, so a dozen chains keep every unit busy; more
// would not fit the 16 vector registers of SSE or AVX beside the two constants.
constexpr int chains = 12;
constexpr int values = chains * lanes;
constexpr long steps = 2000000;  // per timing: values * steps multiply-add pairs

// The constants come from a volatile, so that the compiler can neither fold them (x * 1.0 is x) nor
// compute the loop ahead of time. With m just below 1 and c = 1 - m each value stays near 1: no
// overflow, no subnormals (which would be slow).
volatile double volatile_m = 0.999999;

double seconds_per_timing(double& keep) {
    const double m = volatile_m, c = 1.0 - m;
    double v[values];
    for (int i = 0; i < values; ++i) v[i] = 1.0 + i * 1e-3;
    const auto start = std::chrono::steady_clock::now();
    for (long s = 0; s < steps; ++s)
        for (int i = 0; i < values; ++i) v[i] = v[i] * m + c;  // one multiply, one add
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (double x : v) keep += x;  // the results are used, so none of the work can be left out
    return seconds;
}
}  // namespace

int main() {
    double keep = 0, best = 1e30;
    // The best of 21 short timings: a shared machine only ever makes a timing slower.
    for (int timing = 0; timing < 21; ++timing) best = std::min(best, seconds_per_timing(keep));
    if (keep == 12345.678) std::printf("%g\n", keep);
    const double gflops = 2.0 * values * steps / best / 1e9;  // 2 flop: the multiply and the add
    if (vector_bits == 64)
        std::printf("FP64 peak of this build (separate multiply and add, scalar, one core): %.1f GFLOP/s\n", gflops);
    else
        std::printf("FP64 peak of this build (separate multiply and add, %d-bit vectors, one core): %.1f GFLOP/s\n",
                    vector_bits, gflops);
}
