// make bench's first line: the time ppo::activate takes per value over a layer of 64 (a hidden
// layer's width), for tanh and relu, the median of 9 timings of 20,000 layers each. tanh is our own
// (portable::tanh, the same bits everywhere), evaluated in the layer's loop, which the compiler
// vectorizes; relu is a compare.
#include "ppo.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace {
double ns_per_value(ppo::Activation activation) {
    alignas(64) double v[64];
    double keep = 0;  // what the timed loop computes, printed, so that none of it can be left out
    double times[9];
    for (double& t : times) {
        const auto start = std::chrono::steady_clock::now();
        for (int layer = 0; layer < 20000; ++layer) {
            for (int i = 0; i < 64; ++i) v[i] = (i - 32) * 0.07 + layer * 1e-7;
            ppo::activate(activation, v, 64);
            keep += v[layer & 63];
        }
        t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() * 1e9 / (20000.0 * 64.0);
    }
    std::sort(times, times + 9);
    if (keep == 12345.678) std::printf("%g\n", keep);
    return times[4];
}
}  // namespace

int main() {
    const double tanh_ns = ns_per_value(ppo::Activation::Tanh), relu_ns = ns_per_value(ppo::Activation::Relu);
    std::printf("activate over a layer of 64 values: tanh %.2f ns per value, relu %.2f ns per value (medians of 9)\n",
                tanh_ns, relu_ns);
}
