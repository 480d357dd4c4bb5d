// math_test.cpp: the portable math functions (declared in ppo.hpp section 1, defined in appendix D)
// against the correctly rounded value and against the C library.
//
// The programs give the same numbers on every machine only if exp, log, sin, cos and tanh do, so
// ppo.hpp computes them itself instead of calling the C library (whose results differ between
// versions in the last bit). Here each is held within 1 ulp of the truth at about a million points.
#include <gtest/gtest.h>

#include "ppo.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace {

using ppo::Activation;
using ppo::Rng;

// Each must be within 1 ulp of the correctly rounded value, which the long double version of the
// std:: function gives (64 bits or more of mantissa, rounded once to double), and within 1 ulp of
// the double std:: function itself (glibc's tanh is itself off by up to 2 ulp, so tanh is held to
// 2 there). Special values: NaN stays NaN, the limits are right.

// How many doubles lie between a and b (0: the same double).
long long ulp_distance(double a, double b) {
    if (a == b) return 0;
    if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b) ? 0 : std::numeric_limits<long long>::max();
    auto ordered = [](double d) {
        const auto bits = static_cast<long long>(ppo::portable::to_bits(d));
        return bits < 0 ? std::numeric_limits<long long>::min() - bits : bits;  // negative doubles count down
    };
    const long long x = ordered(a), y = ordered(b);
    return x > y ? x - y : y - x;
}

struct UlpReport {
    long long to_exact = 0, to_std = 0;
    double exact_at = 0, std_at = 0;
};

template <class Ours, class Std, class Exact>
UlpReport compare_function(Ours ours, Std standard, Exact exact, const std::vector<double>& points) {
    UlpReport r;
    for (double x : points) {
        const double mine = ours(x);
        const long long e = ulp_distance(mine, exact(x)), s = ulp_distance(mine, standard(x));
        if (e > r.to_exact) { r.to_exact = e; r.exact_at = x; }
        if (s > r.to_std) { r.to_std = s; r.std_at = x; }
    }
    return r;
}

std::vector<double> uniform_points(std::uint64_t seed, double low, double high, int n) {
    Rng rng(seed);
    std::vector<double> v;
    for (int i = 0; i < n; ++i) v.push_back(rng.uniform(low, high));
    return v;
}
std::vector<double> log_spaced_points(std::uint64_t seed, double low_exponent, double high_exponent, int n, bool both_signs) {
    Rng rng(seed);
    std::vector<double> v;
    for (int i = 0; i < n; ++i) {
        const double x = std::pow(10.0, rng.uniform(low_exponent, high_exponent));
        v.push_back(both_signs && rng.uniform() < 0.5 ? -x : x);
    }
    return v;
}

constexpr bool kLongDoubleIsExact = std::numeric_limits<long double>::digits >= 64;

#define EXPECT_ULPS(report, exact_limit, std_limit, what)                                            \
    do {                                                                                              \
        if (kLongDoubleIsExact) { EXPECT_LE((report).to_exact, exact_limit) << what << ": at x = " << (report).exact_at; } \
        EXPECT_LE((report).to_std, std_limit) << what << " against std::: at x = " << (report).std_at;  \
    } while (0)

TEST(PortableMath, ExpWithinOneUlp) {
    auto ours = [](double x) { return ppo::portable::exp(x); };
    auto standard = [](double x) { return std::exp(x); };
    auto exact = [](double x) { return double(std::exp(static_cast<long double>(x))); };
    for (const auto& points : {uniform_points(1, -745.0, 709.7, 400000), uniform_points(2, -1.0, 1.0, 200000),
                               log_spaced_points(3, -300, 0, 100000, true)})
        EXPECT_ULPS(compare_function(ours, standard, exact, points), 1, 1, "exp");
    EXPECT_EQ(ppo::portable::exp(0.0), 1.0);
    EXPECT_EQ(ppo::portable::exp(-1000.0), 0.0);
    EXPECT_EQ(ppo::portable::exp(1000.0), HUGE_VAL);
    EXPECT_EQ(ppo::portable::exp(-HUGE_VAL), 0.0);
    EXPECT_TRUE(std::isnan(ppo::portable::exp(std::nan(""))));
}

TEST(PortableMath, LogWithinOneUlp) {
    auto ours = [](double x) { return ppo::portable::log(x); };
    auto standard = [](double x) { return std::log(x); };
    auto exact = [](double x) { return double(std::log(static_cast<long double>(x))); };
    for (const auto& points : {log_spaced_points(4, -320, 308, 400000, false), uniform_points(5, 0.5, 2.0, 200000),
                               uniform_points(6, 1e-12, 1.0, 100000)})
        EXPECT_ULPS(compare_function(ours, standard, exact, points), 1, 1, "log");
    EXPECT_EQ(ppo::portable::log(1.0), 0.0);
    EXPECT_EQ(ppo::portable::log(0.0), -HUGE_VAL);
    EXPECT_EQ(ppo::portable::log(HUGE_VAL), HUGE_VAL);
    EXPECT_TRUE(std::isnan(ppo::portable::log(-1.0)));
    EXPECT_TRUE(std::isnan(ppo::portable::log(std::nan(""))));
}

TEST(PortableMath, SinCosWithinOneUlp) {
    // Angles as the programs meet them (a pole within a few degrees, a pendulum that spins, the
    // Box-Muller angle in [0, 2 pi)), large ones, tiny ones, and points next to multiples of pi/2,
    // where the reduction must keep every bit.
    std::vector<double> near_multiples;
    Rng rng(7);
    for (int i = 0; i < 20000; ++i) near_multiples.push_back(double(rng.below(2000) - 1000) * (ppo::pi / 2) + rng.uniform(-1e-6, 1e-6));
    const std::vector<std::vector<double>> sets{uniform_points(8, -0.3, 0.3, 200000), uniform_points(9, -7.0, 7.0, 200000),
                                                uniform_points(10, -1e5, 1e5, 200000), log_spaced_points(11, -300, 0, 50000, true),
                                                near_multiples};
    for (const auto& points : sets) {
        EXPECT_ULPS(compare_function([](double x) { return ppo::portable::sin(x); }, [](double x) { return std::sin(x); },
                                     [](double x) { return double(std::sin(static_cast<long double>(x))); }, points), 1, 1, "sin");
        EXPECT_ULPS(compare_function([](double x) { return ppo::portable::cos(x); }, [](double x) { return std::cos(x); },
                                     [](double x) { return double(std::cos(static_cast<long double>(x))); }, points), 1, 1, "cos");
    }
    EXPECT_EQ(ppo::portable::sin(0.0), 0.0);
    EXPECT_EQ(ppo::portable::cos(0.0), 1.0);
    EXPECT_TRUE(std::isnan(ppo::portable::sin(std::nan(""))));
    EXPECT_TRUE(std::isnan(ppo::portable::cos(HUGE_VAL)));
}

TEST(PortableMath, TanhWithinOneUlp) {
    auto ours = [](double x) { return ppo::portable::tanh(x); };
    auto standard = [](double x) { return std::tanh(x); };
    auto exact = [](double x) { return double(std::tanh(static_cast<long double>(x))); };
    // (The fourth set: the end of the series, where its error is largest, and the switch to m / (m + 2).)
    for (const auto& points : {uniform_points(12, -25.0, 25.0, 400000), uniform_points(13, -1.0, 1.0, 200000),
                               log_spaced_points(14, -300, 1.5, 200000, true), uniform_points(17, 0.45, 0.65, 200000)})
        EXPECT_ULPS(compare_function(ours, standard, exact, points), 1, 2, "tanh");
    for (double x : {20.0, 25.0, 100.0, 1e300, HUGE_VAL}) {
        EXPECT_EQ(ppo::portable::tanh(x), 1.0) << x;
        EXPECT_EQ(ppo::portable::tanh(-x), -1.0) << -x;
    }
    EXPECT_EQ(ppo::portable::tanh(0.0), 0.0);
    EXPECT_TRUE(std::isnan(ppo::portable::tanh(std::nan(""))));
    // A layer's activation applies the same function, vectorized: the same bits.
    std::array<double, 9> v{-30.0, -3.0, -0.5, -1e-9, 0.0, 0.25, 0.9, 7.0, 30.0};
    const std::array<double, 9> before = v;
    ppo::activate(Activation::Tanh, v.data(), int(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(v[i], ppo::portable::tanh(before[i])) << before[i];
    std::array<double, 4> r{-2.0, -1e-3, 1e-3, 2.0};
    ppo::activate(Activation::Relu, r.data(), 4);
    EXPECT_EQ(r, (std::array<double, 4>{0.0, 0.0, 1e-3, 2.0}));
    std::array<double, 2> id{-2.0, 3.0};
    ppo::activate(Activation::Identity, id.data(), 2);
    EXPECT_EQ(id, (std::array<double, 2>{-2.0, 3.0}));
}

TEST(PortableMath, Expm1BoundedWithinTwoUlps) {
    // Used only inside tanh, where its error is divided down; it stays within 2 ulp of exact.
    auto ours = [](double t) { return ppo::portable::expm1_bounded(t); };
    auto standard = [](double t) { return std::expm1(t); };
    auto exact = [](double t) { return double(std::expm1(static_cast<long double>(t))); };
    for (const auto& points : {uniform_points(15, -40.0, 40.0, 400000), log_spaced_points(16, -300, -3, 100000, true)})
        EXPECT_ULPS(compare_function(ours, standard, exact, points), 2, 2, "expm1_bounded");
    EXPECT_EQ(ppo::portable::expm1_bounded(0.0), 0.0);
}

}  // namespace
