// autograd_test.cpp: the tape's gradients against central finite differences, in double precision.
//
// Every op of ppo.hpp's autograd, then whole networks, the two policies and the whole PPO loss.
// The pattern is always the same: make the inputs leaves of a tape, set the mark, build the graph,
// backpropagate; then for each leaf, move its value on the tape by +-h, rewind, rebuild and read
// the root. Central differences with h = 1e-6 are good to about 1e-8 here, so a gradient that
// disagrees by more than 1e-6 (relative + absolute) is wrong, not noisy.
//
// Points are drawn at random but kept at least 1e-3 away from every kink (relu at 0, ties of max
// and min, the bounds of a clamp), where a derivative does not exist and a difference quotient
// straddles two branches. What the ops do exactly at a kink is tested separately, as conventions.
#include <gtest/gtest.h>

#include "ppo.hpp"
#include "gradcheck.hpp"  // the central difference, kinks, the loss case: shared with examples/gradcheck.cpp

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace {

using ppo::Activation;
using ppo::Rng;
using ppo::Tape;
using ppo::Var;

constexpr double kStep = gradcheck::step;         // the finite-difference step
constexpr double kGradTol = gradcheck::tolerance; // relative + absolute tolerance on a gradient
constexpr double kValueTol = 1e-12;               // tape value vs plain value
constexpr double kMargin = gradcheck::kink_margin; // how far every evaluation point stays from a kink

bool near_rel(double a, double b, double tol) { return std::abs(a - b) <= tol * (1.0 + std::abs(b)); }

using gradcheck::Build;
using gradcheck::central_differences;

// Builds `build` over leaves with values `x`, checks the root's value against `plain(x)` and the
// backpropagated gradient of every leaf against finite differences. Returns the gradients.
std::vector<double> check_gradients(const std::string& what, const std::vector<double>& x, const Build& build,
                                    const std::function<double(const std::vector<double>&)>& plain,
                                    int capacity = 512) {
    Tape t(capacity);
    std::vector<Var> leaves;
    for (double v : x) leaves.push_back(t.constant(v));
    t.set_mark();
    const Var root = build(t, leaves);
    const double expected = plain(x);
    EXPECT_TRUE(near_rel(root.value(), expected, kValueTol)) << what << ": tape value " << root.value()
                                                              << " vs plain " << expected;
    t.backward(root);
    std::vector<double> analytic;
    for (const Var& leaf : leaves) analytic.push_back(leaf.grad());
    const std::vector<double> fd = central_differences(t, leaves, build);
    for (std::size_t i = 0; i < x.size(); ++i)
        EXPECT_TRUE(near_rel(analytic[i], fd[i], kGradTol))
            << what << ": d/dx" << i << " backward " << analytic[i] << " vs finite difference " << fd[i];
    return analytic;
}

std::string point_text(const std::vector<double>& x) {
    std::string s = "at (";
    for (std::size_t i = 0; i < x.size(); ++i) s += (i ? ", " : "") + std::to_string(x[i]);
    return s + ")";
}

// A number whose magnitude lies in [low, high], with a random sign.
double signed_magnitude(Rng& rng, double low, double high) {
    const double m = rng.uniform(low, high);
    return rng.uniform() < 0.5 ? -m : m;
}

constexpr int kTrials = 25;

// ---- binary ops, Var with Var ------------------------------------------------------------------

TEST(AutogradOps, AddSubMulDivVarVar) {
    Rng rng(11);
    for (int trial = 0; trial < kTrials; ++trial) {
        const double a = rng.uniform(-3, 3);
        const double b = signed_magnitude(rng, 0.3, 3.0);  // a divisor away from 0
        const std::vector<double> x{a, b};
        const std::string at = point_text(x);
        check_gradients("a + b " + at, x, [](Tape&, const std::vector<Var>& v) { return v[0] + v[1]; },
                        [](const std::vector<double>& p) { return p[0] + p[1]; });
        check_gradients("a - b " + at, x, [](Tape&, const std::vector<Var>& v) { return v[0] - v[1]; },
                        [](const std::vector<double>& p) { return p[0] - p[1]; });
        check_gradients("a * b " + at, x, [](Tape&, const std::vector<Var>& v) { return v[0] * v[1]; },
                        [](const std::vector<double>& p) { return p[0] * p[1]; });
        check_gradients("a / b " + at, x, [](Tape&, const std::vector<Var>& v) { return v[0] / v[1]; },
                        [](const std::vector<double>& p) { return p[0] / p[1]; });
        check_gradients("b / a " + at, {b, signed_magnitude(rng, 0.3, 3.0)},
                        [](Tape&, const std::vector<Var>& v) { return v[0] / v[1]; },
                        [](const std::vector<double>& p) { return p[0] / p[1]; });
    }
}

// The same node as both inputs: both rules add into one gradient.
TEST(AutogradOps, SharedInputAccumulates) {
    Rng rng(12);
    for (int trial = 0; trial < kTrials; ++trial) {
        const std::vector<double> x{signed_magnitude(rng, 0.3, 3.0)};
        const std::string at = point_text(x);
        const auto g_add = check_gradients("a + a " + at, x, [](Tape&, const std::vector<Var>& v) { return v[0] + v[0]; },
                                           [](const std::vector<double>& p) { return 2 * p[0]; });
        EXPECT_DOUBLE_EQ(g_add[0], 2.0);
        const auto g_mul = check_gradients("a * a " + at, x, [](Tape&, const std::vector<Var>& v) { return v[0] * v[0]; },
                                           [](const std::vector<double>& p) { return p[0] * p[0]; });
        EXPECT_DOUBLE_EQ(g_mul[0], 2.0 * x[0]);
        const auto g_sub = check_gradients("a - a " + at, x, [](Tape&, const std::vector<Var>& v) { return v[0] - v[0]; },
                                           [](const std::vector<double>&) { return 0.0; });
        EXPECT_EQ(g_sub[0], 0.0);
        const auto g_div = check_gradients("a / a " + at, x, [](Tape&, const std::vector<Var>& v) { return v[0] / v[0]; },
                                           [](const std::vector<double>&) { return 1.0; });
        EXPECT_NEAR(g_div[0], 0.0, 1e-15);
    }
}

// ---- binary ops mixed with a plain number ------------------------------------------------------

TEST(AutogradOps, MixedWithDouble) {
    Rng rng(13);
    for (int trial = 0; trial < kTrials; ++trial) {
        const double c = rng.uniform(-3, 3);
        const std::vector<double> x{rng.uniform(-3, 3)};
        const std::string at = point_text(x) + " c=" + std::to_string(c);
        const auto g1 = check_gradients("a + c " + at, x, [c](Tape&, const std::vector<Var>& v) { return v[0] + c; },
                                        [c](const std::vector<double>& p) { return p[0] + c; });
        EXPECT_DOUBLE_EQ(g1[0], 1.0);
        const auto g2 = check_gradients("a - c " + at, x, [c](Tape&, const std::vector<Var>& v) { return v[0] - c; },
                                        [c](const std::vector<double>& p) { return p[0] - c; });
        EXPECT_DOUBLE_EQ(g2[0], 1.0);
        const auto g3 = check_gradients("c - a " + at, x, [c](Tape&, const std::vector<Var>& v) { return c - v[0]; },
                                        [c](const std::vector<double>& p) { return c - p[0]; });
        EXPECT_DOUBLE_EQ(g3[0], -1.0);
        const auto g4 = check_gradients("c * a " + at, x, [c](Tape&, const std::vector<Var>& v) { return c * v[0]; },
                                        [c](const std::vector<double>& p) { return c * p[0]; });
        EXPECT_DOUBLE_EQ(g4[0], c);
        const auto g5 = check_gradients("a * c " + at, x, [c](Tape&, const std::vector<Var>& v) { return v[0] * c; },
                                        [c](const std::vector<double>& p) { return p[0] * c; });
        EXPECT_DOUBLE_EQ(g5[0], c);
    }
}

// ---- unary ops ---------------------------------------------------------------------------------

TEST(AutogradOps, NegExpLogTanhSquare) {
    Rng rng(14);
    for (int trial = 0; trial < kTrials; ++trial) {
        const std::vector<double> x{rng.uniform(-3, 3)};
        const std::vector<double> positive{rng.uniform(0.1, 5.0)};
        const std::string at = point_text(x);
        check_gradients("-a " + at, x, [](Tape&, const std::vector<Var>& v) { return -v[0]; },
                        [](const std::vector<double>& p) { return -p[0]; });
        check_gradients("exp " + at, x, [](Tape&, const std::vector<Var>& v) { return exp(v[0]); },
                        [](const std::vector<double>& p) { return std::exp(p[0]); });
        check_gradients("log " + point_text(positive), positive, [](Tape&, const std::vector<Var>& v) { return log(v[0]); },
                        [](const std::vector<double>& p) { return std::log(p[0]); });
        check_gradients("tanh " + at, x, [](Tape&, const std::vector<Var>& v) { return tanh(v[0]); },
                        [](const std::vector<double>& p) { return std::tanh(p[0]); });
        check_gradients("square " + at, x, [](Tape&, const std::vector<Var>& v) { return square(v[0]); },
                        [](const std::vector<double>& p) { return p[0] * p[0]; });
    }
}

TEST(AutogradOps, Relu) {
    Rng rng(15);
    for (int trial = 0; trial < kTrials; ++trial) {
        // Alternate the two branches; never closer than kMargin to the kink at 0.
        const double magnitude = rng.uniform(kMargin, 3.0);
        const std::vector<double> x{trial % 2 ? magnitude : -magnitude};
        const auto g = check_gradients("relu " + point_text(x), x, [](Tape&, const std::vector<Var>& v) { return relu(v[0]); },
                                       [](const std::vector<double>& p) { return std::max(p[0], 0.0); });
        EXPECT_EQ(g[0], x[0] > 0 ? 1.0 : 0.0);
    }
}

TEST(AutogradOps, MaxMin) {
    Rng rng(16);
    for (int trial = 0; trial < kTrials; ++trial) {
        const double a = rng.uniform(-3, 3);
        const double gap = rng.uniform(kMargin, 2.0);
        const std::vector<double> x{a, trial % 2 ? a + gap : a - gap};  // a wins half the time
        const std::string at = point_text(x);
        const auto gmax = check_gradients("max " + at, x, [](Tape&, const std::vector<Var>& v) { return max(v[0], v[1]); },
                                          [](const std::vector<double>& p) { return std::max(p[0], p[1]); });
        const auto gmin = check_gradients("min " + at, x, [](Tape&, const std::vector<Var>& v) { return min(v[0], v[1]); },
                                          [](const std::vector<double>& p) { return std::min(p[0], p[1]); });
        EXPECT_EQ(gmax[0] + gmax[1], 1.0);
        EXPECT_EQ(gmin[0] + gmin[1], 1.0);
        // Inside a bigger expression, so the gradient reaching max/min is not 1.
        check_gradients("max in context " + at, x,
                        [](Tape&, const std::vector<Var>& v) { return square(max(v[0] * v[1], v[0] - v[1])); },
                        [](const std::vector<double>& p) { const double m = std::max(p[0] * p[1], p[0] - p[1]); return m * m; });
    }
}

TEST(AutogradOps, Clamp) {
    Rng rng(17);
    for (int trial = 0; trial < 3 * kTrials; ++trial) {
        const double low = rng.uniform(-2, 0), high = low + rng.uniform(0.5, 2.0);
        double a = 0;
        switch (trial % 3) {  // below, inside, above: each at least kMargin from a bound
            case 0: a = low - rng.uniform(kMargin, 2.0); break;
            case 1: a = rng.uniform(low + kMargin, high - kMargin); break;
            default: a = high + rng.uniform(kMargin, 2.0); break;
        }
        const std::vector<double> x{a};
        const auto g = check_gradients(
            "clamp " + point_text(x) + " to [" + std::to_string(low) + ", " + std::to_string(high) + "]", x,
            [low, high](Tape&, const std::vector<Var>& v) { return clamp(v[0], low, high); },
            [low, high](const std::vector<double>& p) { return std::min(std::max(p[0], low), high); });
        EXPECT_EQ(g[0], trial % 3 == 1 ? 1.0 : 0.0);
    }
}

// ---- n-ary ops -----------------------------------------------------------------------------------

TEST(AutogradOps, DotWithAndWithoutBias) {
    Rng rng(18);
    for (int n : {1, 3, 4, 5, 8, 11}) {  // below, at and above the 4-wide unrolling
        for (int trial = 0; trial < 5; ++trial) {
            std::vector<double> x;  // w[0..n), v[n..2n), bias
            for (int i = 0; i < 2 * n + 1; ++i) x.push_back(rng.uniform(-2, 2));
            const std::string at = "n=" + std::to_string(n) + " trial " + std::to_string(trial);
            auto plain = [n](const std::vector<double>& p, bool bias) {
                double s = bias ? p[std::size_t(2 * n)] : 0.0;
                for (int i = 0; i < n; ++i) s += p[std::size_t(i)] * p[std::size_t(n + i)];
                return s;
            };
            const auto g = check_gradients(
                "dot with bias " + at, x,
                [n](Tape& t, const std::vector<Var>& v) { return ppo::dot(t, v[0].index, v[std::size_t(n)].index, n, v[std::size_t(2 * n)].index); },
                [&](const std::vector<double>& p) { return plain(p, true); });
            EXPECT_DOUBLE_EQ(g[std::size_t(2 * n)], 1.0);
            const auto g0 = check_gradients(
                "dot without bias " + at, x,
                [n](Tape& t, const std::vector<Var>& v) { return ppo::dot(t, v[0].index, v[std::size_t(n)].index, n); },
                [&](const std::vector<double>& p) { return plain(p, false); });
            EXPECT_EQ(g0[std::size_t(2 * n)], 0.0);  // the unused leaf gets nothing
            // The same range as both operands: x . x, whose gradient is 2x.
            const auto gs = check_gradients(
                "dot of a range with itself " + at, x,
                [n](Tape& t, const std::vector<Var>& v) { return ppo::dot(t, v[std::size_t(n)].index, v[std::size_t(n)].index, n); },
                [n](const std::vector<double>& p) { double s = 0; for (int i = 0; i < n; ++i) s += p[std::size_t(n + i)] * p[std::size_t(n + i)]; return s; });
            for (int i = 0; i < n; ++i) EXPECT_NEAR(gs[std::size_t(n + i)], 2.0 * x[std::size_t(n + i)], 1e-15);
            // Nodes made on the tape (after the mark) as operands, inside a bigger expression.
            check_gradients(
                "dot of computed nodes " + at, x,
                [n](Tape& t, const std::vector<Var>& v) {
                    const int w = t.size();
                    for (int i = 0; i < n; ++i) tanh(v[std::size_t(i)]);
                    const int u = t.size();
                    for (int i = 0; i < n; ++i) v[std::size_t(n + i)] * v[std::size_t(2 * n)];
                    return square(ppo::dot(t, w, u, n, v[0].index));
                },
                [n](const std::vector<double>& p) {
                    double s = p[0];
                    for (int i = 0; i < n; ++i) s += std::tanh(p[std::size_t(i)]) * p[std::size_t(n + i)] * p[std::size_t(2 * n)];
                    return s * s;
                });
        }
    }
}

// The neuron node: act(bias + w.x), with its activation carried in the node.
TEST(AutogradOps, DotWithActivation) {
    Rng rng(21);
    for (const Activation act : {Activation::Identity, Activation::Relu, Activation::Tanh}) {
        for (int n : {1, 4, 7, 9}) {
            for (int trial = 0; trial < 8; ++trial) {
                std::vector<double> x;  // w[0..n), v[n..2n), bias
                double z = 0;
                do {  // a relu's pre-activation stays away from 0; half the trials have it off
                    x.clear();
                    for (int i = 0; i < 2 * n + 1; ++i) x.push_back(rng.uniform(-1.5, 1.5));
                    z = x[std::size_t(2 * n)];
                    for (int i = 0; i < n; ++i) z += x[std::size_t(i)] * x[std::size_t(n + i)];
                } while (act == Activation::Relu && (std::abs(z) < kMargin || (z > 0) != (trial % 2 == 0)));
                const std::string what = std::string(ppo::activation_name(act)) + " neuron n=" + std::to_string(n) + " trial " + std::to_string(trial);
                auto plain = [n, act](const std::vector<double>& p) {
                    double s = p[std::size_t(2 * n)];
                    for (int i = 0; i < n; ++i) s += p[std::size_t(i)] * p[std::size_t(n + i)];
                    return act == Activation::Relu ? std::max(s, 0.0) : act == Activation::Tanh ? std::tanh(s) : s;
                };
                const auto g = check_gradients(
                    what, x,
                    [n, act](Tape& t, const std::vector<Var>& v) { return ppo::dot(t, v[0].index, v[std::size_t(n)].index, n, v[std::size_t(2 * n)].index, act); },
                    plain);
                if (act == Activation::Relu) {
                    EXPECT_EQ(g[std::size_t(2 * n)], z > 0 ? 1.0 : 0.0) << what;
                }
                // Inside a bigger expression: the gradient arriving at the neuron is not 1.
                check_gradients(
                    what + " in context", x,
                    [n, act](Tape& t, const std::vector<Var>& v) {
                        const Var y = ppo::dot(t, v[0].index, v[std::size_t(n)].index, n, v[std::size_t(2 * n)].index, act);
                        return square(y) * v[0] + y;
                    },
                    [plain](const std::vector<double>& p) { const double y = plain(p); return y * y * p[0] + y; });
            }
        }
    }
}

// ---- the portable math functions (section 1) ----------------------------------------------------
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
    for (const auto& points : {uniform_points(12, -25.0, 25.0, 400000), uniform_points(13, -1.0, 1.0, 200000),
                               log_spaced_points(14, -300, 1.5, 200000, true)})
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

TEST(AutogradOps, LogSumExp) {
    Rng rng(19);
    for (int n : {1, 2, 3, 6}) {
        for (int trial = 0; trial < 8; ++trial) {
            std::vector<double> x;
            for (int i = 0; i < n; ++i) x.push_back(rng.uniform(-4, 4));
            const auto g = check_gradients(
                "logsumexp n=" + std::to_string(n) + " " + point_text(x), x,
                [n](Tape& t, const std::vector<Var>& v) { return ppo::logsumexp(t, v[0].index, n); },
                [](const std::vector<double>& p) { double s = 0; for (double q : p) s += std::exp(q); return std::log(s); });
            double total = 0;  // the gradient is the softmax: it sums to 1
            for (double gi : g) total += gi;
            EXPECT_NEAR(total, 1.0, 1e-14);
        }
    }
}

// Large logits: the naive log(sum(exp)) overflows; the tape's value and its softmax gradient must not.
TEST(AutogradOps, LogSumExpDoesNotOverflow) {
    Tape t(16);
    const std::array<double, 3> x{1000.0, 1001.0, 999.5};
    for (double v : x) t.constant(v);
    t.set_mark();
    const Var y = ppo::logsumexp(t, 0, 3);
    const double expected = 1001.0 + std::log(std::exp(-1.0) + 1.0 + std::exp(-1.5));
    EXPECT_NEAR(y.value(), expected, 1e-12);
    t.backward(y);
    double z = 0;
    for (double v : x) z += std::exp(v - 1001.0);
    for (int i = 0; i < 3; ++i) {
        EXPECT_TRUE(std::isfinite(t.grad(i)));
        EXPECT_NEAR(t.grad(i), std::exp(x[std::size_t(i)] - 1001.0) / z, 1e-14);
    }
}

// Many ops chained: the chain rule across nodes, including constants made after the mark.
TEST(AutogradOps, CompositeExpression) {
    Rng rng(20);
    for (int trial = 0; trial < kTrials; ++trial) {
        const std::vector<double> x{rng.uniform(-1, 1), rng.uniform(0.2, 2.0), rng.uniform(-1, 1), signed_magnitude(rng, 0.4, 1.5)};
        check_gradients(
            "composite " + point_text(x), x,
            [](Tape&, const std::vector<Var>& v) {
                const Var a = v[0], b = v[1], c = v[2], d = v[3];
                return log(exp(a) * b + square(c) + 0.5) / tanh(d) - 2.0 * (a * c) + (b - 1.5) * 3.0 - (0.25 - -c);
            },
            [](const std::vector<double>& p) {
                return std::log(std::exp(p[0]) * p[1] + p[2] * p[2] + 0.5) / std::tanh(p[3]) - 2.0 * (p[0] * p[2]) +
                       (p[1] - 1.5) * 3.0 - (0.25 + p[2]);
            });
    }
}

// ---- what the ops do exactly at a kink (PyTorch's conventions) --------------------------------

TEST(AutogradConventions, KinkGradients) {
    auto grads_of = [](std::vector<double> x, const Build& build) {
        Tape t(32);
        std::vector<Var> leaves;
        for (double v : x) leaves.push_back(t.constant(v));
        t.set_mark();
        t.backward(build(t, leaves));
        std::vector<double> g;
        for (const Var& l : leaves) g.push_back(l.grad());
        return g;
    };
    // relu'(0) = 0
    EXPECT_EQ(grads_of({0.0}, [](Tape&, const std::vector<Var>& v) { return relu(v[0]); })[0], 0.0);
    // a tie of max or min splits the gradient in half, as torch.max/torch.min
    const auto gmax = grads_of({1.5, 1.5}, [](Tape&, const std::vector<Var>& v) { return max(v[0], v[1]); });
    EXPECT_EQ(gmax[0], 0.5);
    EXPECT_EQ(gmax[1], 0.5);
    const auto gmin = grads_of({-2.0, -2.0}, [](Tape&, const std::vector<Var>& v) { return min(v[0], v[1]); });
    EXPECT_EQ(gmin[0], 0.5);
    EXPECT_EQ(gmin[1], 0.5);
    // clamp passes the gradient on its bounds (inclusive, as torch.clamp)
    EXPECT_EQ(grads_of({-1.0}, [](Tape&, const std::vector<Var>& v) { return clamp(v[0], -1.0, 2.0); })[0], 1.0);
    EXPECT_EQ(grads_of({2.0}, [](Tape&, const std::vector<Var>& v) { return clamp(v[0], -1.0, 2.0); })[0], 1.0);
}

// ---- the tape's own rules: the mark, rewinding, seeds, accumulation -----------------------------

TEST(AutogradTape, LeavesAccumulateAndRebuiltGraphsStartFromZero) {
    Tape t(64);
    const Var a = t.constant(0.7), b = t.constant(-1.3);
    t.set_mark();
    EXPECT_EQ(t.mark(), 2);
    auto build = [&] { return tanh(a * b) + square(a); };
    const Var y1 = build();
    t.backward(y1);
    const double ga = a.grad(), gb = b.grad();
    const double sech2 = 1.0 - std::tanh(0.7 * -1.3) * std::tanh(0.7 * -1.3);
    EXPECT_NEAR(ga, sech2 * -1.3 + 2 * 0.7, 1e-15);
    EXPECT_NEAR(gb, sech2 * 0.7, 1e-15);

    // Rewind and rebuild: backward clears the rebuilt nodes' gradients before it starts, but the
    // leaves below the mark accumulate.
    t.rewind();
    EXPECT_EQ(t.size(), 2);
    const Var y2 = build();
    EXPECT_EQ(y2.index, y1.index);  // the same slots are reused
    t.backward(y2);
    EXPECT_DOUBLE_EQ(a.grad(), 2 * ga);
    EXPECT_DOUBLE_EQ(b.grad(), 2 * gb);

    // Zeroed by hand, a rebuilt graph gives exactly the first gradients again.
    t.grad(a.index) = t.grad(b.index) = 0.0;
    t.rewind();
    t.backward(build());
    EXPECT_EQ(a.grad(), ga);
    EXPECT_EQ(b.grad(), gb);

    // The seed scales everything (PPO seeds each sample with 1/batch).
    t.grad(a.index) = t.grad(b.index) = 0.0;
    t.rewind();
    t.backward(build(), 0.25);
    EXPECT_DOUBLE_EQ(a.grad(), 0.25 * ga);
    EXPECT_DOUBLE_EQ(b.grad(), 0.25 * gb);
}

// Backward from an intermediate node: nodes made after it (and so not its inputs) get nothing.
TEST(AutogradTape, BackwardFromAnIntermediateNode) {
    Tape t(32);
    const Var a = t.constant(2.0);
    t.set_mark();
    const Var mid = square(a);      // 4
    const Var later = exp(mid);     // made after mid
    t.backward(mid);
    EXPECT_EQ(a.grad(), 4.0);
    EXPECT_EQ(later.grad(), 0.0);
}

TEST(AutogradTape, CapacityOverflowAborts) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(
        {
            Tape t(3);
            const Var a = t.constant(1.0);
            const Var b = a + a;  // 2 nodes
            (void)(b * 2.0);      // a constant and a product: one too many
        },
        "tape capacity 3 exceeded");
}

// =================================================================================================
// Networks
// =================================================================================================

// A naive forward straight from the documented layout (W[out][in] row-major, then b[out], layer by
// layer), that also reports how close any hidden pre-activation comes to relu's kink.
template <class Net>
double reference_forward(const double* params, const double* x, double* y) {
    std::vector<double> input(x, x + Net::inputs);
    double closest = 1e300;
    for (int l = 0; l < Net::num_layers; ++l) {
        const int in = Net::widths[std::size_t(l)], out = Net::widths[std::size_t(l + 1)];
        const bool last = l + 1 == Net::num_layers;
        std::vector<double> output(static_cast<std::size_t>(out));
        for (int o = 0; o < out; ++o) {
            double s = params[out * in + o];
            for (int i = 0; i < in; ++i) s += params[o * in + i] * input[std::size_t(i)];
            if (!last) {
                closest = std::min(closest, std::abs(s));
                s = Net::activation == Activation::Relu ? std::max(s, 0.0) : std::tanh(s);
            }
            output[std::size_t(o)] = s;
        }
        params += out * in + out;
        input = output;
    }
    std::copy(input.begin(), input.end(), y);
    return closest;
}

template <class Net>
void check_mlp(std::uint64_t seed) {
    constexpr int P = Net::num_params, In = Net::inputs, Out = Net::outputs;
    Rng rng(seed);
    int checked = 0;
    for (int attempt = 0; checked < 6 && attempt < 100; ++attempt) {
        std::vector<double> params(static_cast<std::size_t>(P));
        Net::initialize(params.data(), rng);
        for (double& p : params) p *= 2.0;  // larger than PyTorch's init, so that relus switch off too
        std::vector<double> x(static_cast<std::size_t>(In));
        for (double& v : x) v = rng.normal();

        std::array<double, Out> y{}, y_ref{};
        Net::forward(params.data(), x.data(), y.data());
        std::vector<double> torch_params(static_cast<std::size_t>(P));  // the reference reads PyTorch's layout
        Net::to_torch(params.data(), torch_params.data());
        const double closest = reference_forward<Net>(torch_params.data(), x.data(), y_ref.data());
        for (int k = 0; k < Out; ++k) EXPECT_NEAR(y[std::size_t(k)], y_ref[std::size_t(k)], 1e-12) << "output " << k;
        if (Net::activation == Activation::Relu && closest < kMargin) continue;  // too near a kink
        ++checked;

        std::array<double, Out> c{};  // the scalar function: sum_k c_k y_k + 0.3 y_0^2
        for (double& ck : c) ck = rng.uniform(-1, 1);
        Tape t(P + In + Net::tape_nodes + 4 * Out + 8);
        std::vector<Var> leaves;
        for (double p : params) leaves.push_back(t.constant(p));
        for (double v : x) leaves.push_back(t.constant(v));
        t.set_mark();

        // The tape forward's outputs equal the plain forward's, and it uses exactly tape_nodes nodes.
        const int first = Net::forward(t, 0, P);
        EXPECT_EQ(t.size() - t.mark(), Net::tape_nodes);
        EXPECT_EQ(first, t.size() - Out);
        for (int k = 0; k < Out; ++k) EXPECT_NEAR(t.value(first + k), y[std::size_t(k)], 1e-12) << "output " << k;
        t.rewind();

        const Build build = [&c](Tape& tape, const std::vector<Var>&) {
            const int out = Net::forward(tape, 0, P);
            Var s = 0.3 * square(tape.var(out));
            for (int k = 0; k < Out; ++k) s = s + c[std::size_t(k)] * tape.var(out + k);
            return s;
        };
        const Var root = build(t, leaves);
        t.backward(root);
        std::vector<double> analytic;
        for (const Var& l : leaves) analytic.push_back(l.grad());
        const std::vector<double> fd = central_differences(t, leaves, build);
        int nonzero = 0;
        for (int i = 0; i < P + In; ++i) {
            EXPECT_TRUE(near_rel(analytic[std::size_t(i)], fd[std::size_t(i)], kGradTol))
                << (i < P ? "parameter " + std::to_string(i) : "input " + std::to_string(i - P)) << ": backward "
                << analytic[std::size_t(i)] << " vs finite difference " << fd[std::size_t(i)];
            nonzero += analytic[std::size_t(i)] != 0.0;
        }
        EXPECT_GE(nonzero, Out);  // not vacuous: at least the output biases get c_k (+ 0.6 y_0)
    }
    EXPECT_EQ(checked, 6) << "could not find points away from the relu kinks";
}

TEST(AutogradMlp, Sizes) {
    using Net = ppo::Mlp<3, 2, Activation::Tanh, 5, 4>;
    EXPECT_EQ(Net::num_layers, 3);
    EXPECT_EQ(Net::num_params, (5 * 3 + 5) + (4 * 5 + 4) + (2 * 4 + 2));
    EXPECT_EQ(Net::max_width, 5);
    EXPECT_EQ(Net::tape_nodes, 5 + 4 + 2);  // one node per unit (a layer's record covers its units)
    EXPECT_EQ(Net::layer_activation(0), Activation::Tanh);
    EXPECT_EQ(Net::layer_activation(1), Activation::Tanh);
    EXPECT_EQ(Net::layer_activation(2), Activation::Identity);  // the output layer is linear
    using Linear = ppo::Mlp<4, 3, Activation::Relu>;
    EXPECT_EQ(Linear::num_layers, 1);
    EXPECT_EQ(Linear::num_params, 3 * 4 + 3);
    EXPECT_EQ(Linear::tape_nodes, 3);
    EXPECT_EQ(Linear::layer_activation(0), Activation::Identity);
}

TEST(AutogradMlp, TanhTwoHiddenLayers) { check_mlp<ppo::Mlp<3, 2, Activation::Tanh, 5, 4>>(31); }
TEST(AutogradMlp, ReluTwoHiddenLayers) { check_mlp<ppo::Mlp<3, 2, Activation::Relu, 5, 4>>(32); }
TEST(AutogradMlp, ReluOneHiddenLayer) { check_mlp<ppo::Mlp<4, 3, Activation::Relu, 6>>(33); }
TEST(AutogradMlp, LinearNoHiddenLayer) { check_mlp<ppo::Mlp<4, 3, Activation::Tanh>>(34); }
TEST(AutogradMlp, WideTanhThreeHiddenLayers) { check_mlp<ppo::Mlp<5, 1, Activation::Tanh, 9, 7, 3>>(35); }

// =================================================================================================
// Policies
// =================================================================================================

template <int N>
void check_categorical(std::uint64_t seed) {
    using P = ppo::Categorical<N>;
    Rng rng(seed);
    for (int trial = 0; trial < 10; ++trial) {
        std::vector<double> logits(static_cast<std::size_t>(N));
        for (double& l : logits) l = 2.0 * rng.normal();
        // Independent reference: softmax, log p, entropy.
        double z = 0;
        for (double l : logits) z += std::exp(l);
        double reference_entropy = 0;
        for (double l : logits) reference_entropy -= std::exp(l) / z * std::log(std::exp(l) / z);
        EXPECT_NEAR(P::entropy(logits.data(), nullptr), reference_entropy, 1e-12);

        for (int a = 0; a < N; ++a) {
            const double action = a;
            const std::string what = "Categorical<" + std::to_string(N) + "> action " + std::to_string(a) + " logits " + point_text(logits);
            const double plain_lp = P::log_prob(logits.data(), nullptr, &action);
            EXPECT_NEAR(plain_lp, std::log(std::exp(logits[std::size_t(a)]) / z), 1e-12) << what;

            // The graph fits in the policy's declared node count.
            {
                Tape t(N + P::tape_nodes);
                for (double l : logits) t.constant(l);
                t.set_mark();
                P::log_prob_entropy(t, 0, 0, &action);
                EXPECT_LE(t.size() - t.mark(), P::tape_nodes);
            }
            const auto g_lp = check_gradients(
                "log_prob " + what, logits,
                [action](Tape& t, const std::vector<Var>& v) { return P::log_prob_entropy(t, v[0].index, 0, &action).first; },
                [action](const std::vector<double>& l) { return P::log_prob(l.data(), nullptr, &action); });
            for (int i = 0; i < N; ++i)  // d log p_a / d logit_i = [i == a] - p_i
                EXPECT_NEAR(g_lp[std::size_t(i)], (i == a ? 1.0 : 0.0) - std::exp(logits[std::size_t(i)]) / z, 1e-12) << what;
            check_gradients(
                "entropy " + what, logits,
                [action](Tape& t, const std::vector<Var>& v) { return P::log_prob_entropy(t, v[0].index, 0, &action).second; },
                [](const std::vector<double>& l) { return P::entropy(l.data(), nullptr); });
            // Both together, as the loss uses them.
            check_gradients(
                "log_prob - 0.3 entropy " + what, logits,
                [action](Tape& t, const std::vector<Var>& v) {
                    const auto [lp, h] = P::log_prob_entropy(t, v[0].index, 0, &action);
                    return lp - 0.3 * h;
                },
                [action](const std::vector<double>& l) { return P::log_prob(l.data(), nullptr, &action) - 0.3 * P::entropy(l.data(), nullptr); });
        }
    }
}

TEST(AutogradPolicy, CategoricalTwo) { check_categorical<2>(41); }
TEST(AutogradPolicy, CategoricalThree) { check_categorical<3>(42); }
TEST(AutogradPolicy, CategoricalFive) { check_categorical<5>(43); }

TEST(AutogradPolicy, GaussianTwo) {
    using P = ppo::Gaussian<2>;
    Rng rng(44);
    for (int trial = 0; trial < 20; ++trial) {
        // Leaves: mean[0], mean[1], log_std[0], log_std[1].
        const std::vector<double> x{rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 0.8), rng.uniform(-1.5, 0.8)};
        std::array<double, 2> action{};
        for (int j = 0; j < 2; ++j) action[std::size_t(j)] = x[std::size_t(j)] + std::exp(x[std::size_t(2 + j)]) * rng.normal();
        const std::string what = "Gaussian<2> " + point_text(x) + " action (" + std::to_string(action[0]) + ", " + std::to_string(action[1]) + ")";

        // Independent reference: the product of two normal densities.
        double density = 1;
        for (int j = 0; j < 2; ++j) {
            const double sd = std::exp(x[std::size_t(2 + j)]), d = action[std::size_t(j)] - x[std::size_t(j)];
            density *= std::exp(-d * d / (2 * sd * sd)) / (sd * std::sqrt(2 * ppo::pi));
        }
        EXPECT_NEAR(P::log_prob(x.data(), x.data() + 2, action.data()), std::log(density), 1e-12) << what;
        EXPECT_NEAR(P::entropy(x.data(), x.data() + 2), 2 * 0.5 * std::log(2 * ppo::pi * std::exp(1.0)) + x[2] + x[3], 1e-12) << what;
        {
            Tape t(4 + P::tape_nodes);
            for (double v : x) t.constant(v);
            t.set_mark();
            P::log_prob_entropy(t, 0, 2, action.data());
            EXPECT_LE(t.size() - t.mark(), P::tape_nodes);
        }

        check_gradients(
            "log_prob " + what, x,
            [action](Tape& t, const std::vector<Var>& v) { return P::log_prob_entropy(t, v[0].index, v[2].index, action.data()).first; },
            [action](const std::vector<double>& p) { return P::log_prob(p.data(), p.data() + 2, action.data()); });
        const auto g_h = check_gradients(
            "entropy " + what, x,
            [action](Tape& t, const std::vector<Var>& v) { return P::log_prob_entropy(t, v[0].index, v[2].index, action.data()).second; },
            [](const std::vector<double>& p) { return P::entropy(p.data(), p.data() + 2); });
        EXPECT_EQ(g_h[0], 0.0);  // the entropy does not depend on the mean
        EXPECT_EQ(g_h[1], 0.0);
        EXPECT_DOUBLE_EQ(g_h[2], 1.0);
        EXPECT_DOUBLE_EQ(g_h[3], 1.0);
        check_gradients(
            "log_prob + 0.1 entropy " + what, x,
            [action](Tape& t, const std::vector<Var>& v) {
                const auto [lp, h] = P::log_prob_entropy(t, v[0].index, v[2].index, action.data());
                return lp + 0.1 * h;
            },
            [action](const std::vector<double>& p) { return P::log_prob(p.data(), p.data() + 2, action.data()) + 0.1 * P::entropy(p.data(), p.data() + 2); });
    }
}

// =================================================================================================
// The whole PPO loss
// =================================================================================================

// The model and its minibatch come from gradcheck::make_loss_case (tests/gradcheck.hpp): every
// branch of the loss is taken by some row, and no row sits on a kink.
using gradcheck::LossFixture;

// The loss computed from its definition on plain arrays, without the tape.
template <class Model>
ppo::LossStats reference_loss(const Model& model, const LossFixture<Model>& f, const ppo::LossSettings& s) {
    using Policy = typename Model::Policy;
    const int n = f.batch;
    double mean = 0, sd = 1;
    if (s.normalize_advantages) {
        for (int k = 0; k < n; ++k) mean += f.advantages[std::size_t(f.indices[std::size_t(k)])] / n;
        double ss = 0;
        for (int k = 0; k < n; ++k) ss += std::pow(f.advantages[std::size_t(f.indices[std::size_t(k)])] - mean, 2);
        sd = std::sqrt(ss / (n - 1)) + 1e-8;
    }
    ppo::LossStats st;
    for (int k = 0; k < n; ++k) {
        const int row = f.indices[std::size_t(k)];
        const double* obs = &f.observations[std::size_t(row * Model::obs_dim)];
        std::array<double, Policy::actor_outputs> out{};
        model.actor_outputs(obs, out.data());
        const double* action = &f.actions[std::size_t(row * Model::action_size)];
        const double lp = Policy::log_prob(out.data(), model.own_params(), action);
        const double h = Policy::entropy(out.data(), model.own_params());
        const double r = std::exp(lp - f.old_log_probs[std::size_t(row)]);
        const double a = (f.advantages[std::size_t(row)] - mean) / sd;
        const double pg = std::max(-a * r, -a * std::clamp(r, 1 - s.clip_range, 1 + s.clip_range));
        const double v = model.value(obs), ret = f.returns[std::size_t(row)], old = f.old_values[std::size_t(row)];
        double vl = 0.5 * (v - ret) * (v - ret);
        if (s.clip_value_loss) {
            const double vc = old + std::clamp(v - old, -s.clip_range, s.clip_range);
            vl = 0.5 * std::max((v - ret) * (v - ret), (vc - ret) * (vc - ret));
        }
        st.pg_loss += pg / n;
        st.v_loss += vl / n;
        st.entropy += h / n;
        st.loss += (pg - s.entropy_coef * h + s.value_coef * vl) / n;
        st.approx_kl += ((r - 1) - std::log(r)) / n;
        st.clipfrac += (std::abs(r - 1) > s.clip_range ? 1.0 : 0.0) / n;
    }
    return st;
}

template <class Model>
void check_loss(std::uint64_t seed) {
    for (const bool clip_value_loss : {false, true}) {
        for (const bool normalize_advantages : {false, true}) {
            SCOPED_TRACE("seed " + std::to_string(seed) + " clip_value_loss=" + std::to_string(clip_value_loss) +
                         " normalize_advantages=" + std::to_string(normalize_advantages));
            ppo::LossSettings settings;
            settings.clip_range = 0.2;
            settings.value_coef = 0.7;
            settings.entropy_coef = 0.05;
            settings.clip_value_loss = clip_value_loss;
            settings.normalize_advantages = normalize_advantages;

            auto model = std::make_unique<Model>();
            auto f = std::make_unique<LossFixture<Model>>();
            gradcheck::make_loss_case(*model, *f, seed, settings.clip_range);
            const ppo::Minibatch batch = f->minibatch();

            // The values: the tape's loss is the loss as defined, computed without the tape.
            const ppo::LossStats stats = ppo::loss_and_gradients(*model, batch, settings);
            const ppo::LossStats ref = reference_loss(*model, *f, settings);
            EXPECT_TRUE(std::isfinite(stats.loss));
            EXPECT_NEAR(stats.loss, ref.loss, 1e-12);
            EXPECT_NEAR(stats.pg_loss, ref.pg_loss, 1e-12);
            EXPECT_NEAR(stats.v_loss, ref.v_loss, 1e-12);
            EXPECT_NEAR(stats.entropy, ref.entropy, 1e-12);
            EXPECT_NEAR(stats.approx_kl, ref.approx_kl, 1e-12);
            EXPECT_DOUBLE_EQ(stats.clipfrac, ref.clipfrac);
            EXPECT_DOUBLE_EQ(stats.clipfrac, 4.0 / 6.0);  // rows 0 to 3 are outside the clip range, by construction
            EXPECT_EQ(model->tape.size(), Model::num_params);  // the tape is rewound to the parameters

            const std::vector<double> analytic(model->grads(), model->grads() + Model::num_params);
            // loss_and_gradients zeroes the gradients itself: a second call gives the same ones.
            ppo::loss_and_gradients(*model, batch, settings);
            for (int i = 0; i < Model::num_params; ++i) EXPECT_EQ(model->grads()[i], analytic[std::size_t(i)]) << "parameter " << i;

            double actor_norm = 0, own_norm = 0, critic_norm = 0;
            for (int i = 0; i < Model::num_params; ++i) {
                double& p = model->params()[i];
                const double saved = p;
                p = saved + kStep;
                const double up = ppo::loss_and_gradients(*model, batch, settings).loss;
                p = saved - kStep;
                const double down = ppo::loss_and_gradients(*model, batch, settings).loss;
                p = saved;
                const double fd = (up - down) / (2 * kStep);
                const double g = analytic[std::size_t(i)];
                EXPECT_TRUE(near_rel(g, fd, kGradTol)) << "parameter " << i << ": backward " << g << " vs finite difference " << fd;
                (i < Model::own_offset ? actor_norm : i < Model::critic_offset ? own_norm : critic_norm) += g * g;
            }
            EXPECT_GT(actor_norm, 1e-8);
            EXPECT_GT(critic_norm, 1e-8);
            if (Model::Policy::num_own_params > 0) {
                EXPECT_GT(own_norm, 1e-8);
            }
        }
    }
}

using CategoricalModel = ppo::ActorCritic<ppo::Categorical<3>, ppo::Mlp<4, 3, Activation::Tanh, 6>, ppo::Mlp<4, 1, Activation::Tanh, 6>>;
using GaussianModel = ppo::ActorCritic<ppo::Gaussian<2>, ppo::Mlp<4, 2, Activation::Relu, 6>, ppo::Mlp<4, 1, Activation::Relu, 6>>;

TEST(AutogradPpoLoss, LayoutOfParameters) {
    EXPECT_EQ(CategoricalModel::own_offset, CategoricalModel::Actor::num_params);
    // The critic starts at the first multiple of 8 (a cache line) after the actor and log_std.
    auto round_up_8 = [](int n) { return (n + 7) / 8 * 8; };
    EXPECT_EQ(CategoricalModel::critic_offset, round_up_8(CategoricalModel::own_offset));
    EXPECT_EQ(CategoricalModel::num_params, CategoricalModel::critic_offset + CategoricalModel::Critic::num_params);
    EXPECT_EQ(GaussianModel::critic_offset, round_up_8(GaussianModel::own_offset + 2));
    EXPECT_EQ(GaussianModel::num_params, GaussianModel::critic_offset + GaussianModel::Critic::num_params);
}

TEST(AutogradPpoLoss, CategoricalTanhGradientsMatchFiniteDifferences) {
    for (std::uint64_t seed : {51u, 52u, 53u}) check_loss<CategoricalModel>(seed);
}

TEST(AutogradPpoLoss, GaussianReluGradientsMatchFiniteDifferences) {
    for (std::uint64_t seed : {61u, 62u, 63u}) check_loss<GaussianModel>(seed);
}

}  // namespace

// =================================================================================================
// The fast layer kernels (ppo.hpp 2.3) against the plain versions they replace
// =================================================================================================
// The forward and the input gradient add their sums in another order than the plain loops (partial
// sums, for the vector lanes), so they agree to rounding: within a few units of 1e-16 times the
// sum of the magnitudes of the terms. The minibatch's weight gradient adds every entry in the same
// order as the plain per-sample updates, so it must agree to the last bit.
namespace {

template <int In, int Out>
void check_layer_kernels(std::uint64_t seed) {
    Rng rng(seed);
    ppo::AlignedDoubles w(In * Out + Out), x(In), dz(Out);
    for (std::size_t i = 0; i < w.size(); ++i) w.data()[i] = rng.normal();
    for (int i = 0; i < In; ++i) x.data()[i] = rng.normal();
    for (int o = 0; o < Out; ++o) dz.data()[o] = rng.normal();
    const double* W = w.data();
    const double* b = W + In * Out;
    std::array<double, Out> fast{}, plain{};
    ppo::layer_forward<In, Out>(W, b, x.data(), fast.data());
    ppo::layer_forward_plain(W, b, x.data(), In, Out, plain.data());
    for (int o = 0; o < Out; ++o) {
        double magnitude = std::abs(b[o]);
        for (int i = 0; i < In; ++i) magnitude += std::abs(W[i * Out + o] * x.data()[i]);
        EXPECT_NEAR(fast[std::size_t(o)], plain[std::size_t(o)], 4.0 * In * 1.2e-16 * magnitude) << In << "x" << Out << " forward, output " << o;
    }
    std::array<double, In> gx_fast{}, gx_plain{};
    ppo::add_input_gradient<In, Out>(W, dz.data(), gx_fast.data());
    ppo::add_input_gradient_plain(W, dz.data(), In, Out, gx_plain.data());
    for (int i = 0; i < In; ++i) {
        double magnitude = 0.0;
        for (int o = 0; o < Out; ++o) magnitude += std::abs(W[i * Out + o] * dz.data()[o]);
        EXPECT_NEAR(gx_fast[std::size_t(i)], gx_plain[std::size_t(i)], 4.0 * Out * 1.2e-16 * magnitude) << In << "x" << Out << " input gradient " << i;
    }
    // The minibatch input gradient, from W transposed (multiples of 8 only): add_input_gradient's bits.
    if constexpr (In % 8 == 0 && Out % 8 == 0) {
        constexpr int rows = 5;
        std::vector<double> wt(std::size_t(In * Out)), dz_each(std::size_t(rows * Out)), gx_rows(std::size_t(rows * In), 0.0),
            gx_each(std::size_t(rows * In), 0.0);
        for (int i = 0; i < In; ++i)
            for (int o = 0; o < Out; ++o) wt[std::size_t(o * In + i)] = W[i * Out + o];
        for (double& d : dz_each) d = rng.normal();
        ppo::add_input_gradient_rows<In, Out>(wt.data(), dz_each.data(), rows, gx_rows.data());
        for (int s = 0; s < rows; ++s) ppo::add_input_gradient<In, Out>(W, dz_each.data() + s * Out, gx_each.data() + s * In);
        for (int k = 0; k < rows * In; ++k) EXPECT_EQ(gx_rows[std::size_t(k)], gx_each[std::size_t(k)]) << In << "x" << Out << " input gradient row " << k;
    }
    // The minibatch weight gradient: 37 samples (not a multiple of anything), fast against plain.
    constexpr int samples = 37;
    ppo::AlignedDoubles x_rows(std::size_t(samples * In)), dz_rows(std::size_t(samples * Out));
    for (int k = 0; k < samples * In; ++k) x_rows.data()[k] = rng.normal();
    for (int k = 0; k < samples * Out; ++k) dz_rows.data()[k] = rng.normal();
    std::vector<double> gw_fast(std::size_t(In * Out)), gw_plain(std::size_t(In * Out));
    ppo::sum_weight_gradient<In, Out>(x_rows.data(), dz_rows.data(), samples, gw_fast.data());
    for (int s = 0; s < samples; ++s) ppo::add_outer_product(gw_plain.data(), x_rows.data() + s * In, dz_rows.data() + s * Out, In, Out);
    for (int k = 0; k < In * Out; ++k) EXPECT_EQ(gw_fast[std::size_t(k)], gw_plain[std::size_t(k)]) << In << "x" << Out << " weight gradient " << k;
}

}  // namespace

TEST(FastLayer, KernelsMatchThePlainVersions) {
    check_layer_kernels<4, 128>(51);    // CartPole's hidden layer
    check_layer_kernels<128, 2>(52);    // its logits
    check_layer_kernels<128, 1>(53);    // its value
    check_layer_kernels<3, 64>(54);     // Pendulum's first layer
    check_layer_kernels<64, 64>(55);    // its second
    check_layer_kernels<64, 1>(56);
    check_layer_kernels<5, 3>(57);      // narrow, odd sizes
    check_layer_kernels<9, 13>(58);     // wide, not a multiple of any vector width
    check_layer_kernels<16, 40>(59);    // a block of 32 outputs and a rest of 8
    check_layer_kernels<40, 16>(64);    // the minibatch input gradient: a block of 32 inputs and a rest of 8
    check_layer_kernels<128, 64>(65);
    check_layer_kernels<1, 1>(60);
}

// Through the whole PPO loss: the minibatch path (kept rows, one product per layer at the end)
// gives every gradient bit for bit as the plain path (each sample's rank-1 updates).
template <class Model>
void check_batched_equals_plain(std::uint64_t seed, int batch) {
    auto fast = std::make_unique<Model>();
    Rng rng(seed);
    fast->initialize(rng, 1.0, 1.0, -0.3);
    auto plain = std::make_unique<Model>(*fast);
    const std::size_t n = static_cast<std::size_t>(batch);
    std::vector<double> obs(n * Model::obs_dim), actions(n * Model::action_size), old_log_probs(n), advantages(n), returns(n), old_values(n);
    std::vector<int> indices(n);
    for (int k = 0; k < batch; ++k) {
        indices[std::size_t(k)] = (k * 7) % batch;
        for (int i = 0; i < Model::obs_dim; ++i) obs[std::size_t(k * Model::obs_dim + i)] = rng.normal();
        for (int j = 0; j < Model::action_size; ++j)
            actions[std::size_t(k * Model::action_size + j)] = Model::Policy::discrete ? double(rng.below(Model::Policy::actor_outputs)) : rng.normal();
        old_log_probs[std::size_t(k)] = -1.0 + 0.2 * rng.normal();
        advantages[std::size_t(k)] = rng.normal();
        returns[std::size_t(k)] = rng.normal();
        old_values[std::size_t(k)] = rng.normal();
    }
    const ppo::Minibatch mb{batch, indices.data(), obs.data(), actions.data(), old_log_probs.data(), advantages.data(), returns.data(), old_values.data()};
    ppo::LossSettings batched, unbatched;
    unbatched.batched_layers = false;
    fast->reserve_minibatch(batch);
    const ppo::LossStats a = ppo::loss_and_gradients(*fast, mb, batched);
    const ppo::LossStats b = ppo::loss_and_gradients(*plain, mb, unbatched);
    EXPECT_EQ(a.loss, b.loss);
    int nonzero = 0;
    for (int i = 0; i < Model::num_params; ++i) {
        EXPECT_EQ(fast->grads()[i], plain->grads()[i]) << "parameter " << i;
        nonzero += fast->grads()[i] != 0.0;
    }
    EXPECT_GT(nonzero, Model::num_params / 2);  // not vacuous
}

TEST(FastLayer, MinibatchGradientsEqualThePlainOnesBitForBit) {
    check_batched_equals_plain<ppo::ActorCritic<ppo::Categorical<2>, ppo::Mlp<4, 2, Activation::Relu, 128>, ppo::Mlp<4, 1, Activation::Relu, 128>>>(61, 128);
    check_batched_equals_plain<ppo::ActorCritic<ppo::Gaussian<1>, ppo::Mlp<3, 1, Activation::Tanh, 64, 64>, ppo::Mlp<3, 1, Activation::Tanh, 64, 64>>>(62, 64);
    check_batched_equals_plain<ppo::ActorCritic<ppo::Categorical<3>, ppo::Mlp<5, 3, Activation::Tanh, 9, 13>, ppo::Mlp<5, 1, Activation::Relu, 7>>>(63, 37);
}
