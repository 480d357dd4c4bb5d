// autograd_test.cpp: the tape's gradients against central finite differences, in double precision
// (ppo.hpp section 2: 2.1 the tape, 2.2 the ops, 2.3 the layer op, with its fast kernels of
// appendix E against their plain versions).
//
// The pattern is always the same: make the inputs leaves of a tape, set the mark, build the graph,
// backpropagate; then for each leaf, move its value on the tape by +-h, rewind, rebuild and read
// the root. Central differences with h = 1e-6 are good to about 1e-8 here, so a gradient that
// disagrees by more than 1e-6 (relative + absolute) is wrong, not noisy. The networks, the policies
// and the whole PPO loss are checked the same way in networks_test.cpp, policies_test.cpp and
// losses_test.cpp.
//
// Points are drawn at random but kept at least 1e-3 away from every kink (relu at 0, ties of max
// and min, the bounds of a clamp), where a derivative does not exist and a difference quotient
// straddles two branches. What the ops do exactly at a kink is tested separately, as conventions.
#include <gtest/gtest.h>

#include "ppo.hpp"
#include "test_helpers.hpp"  // check_gradients: the central difference of tests/gradcheck.hpp, checked

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace {

using ppo::Activation;
using ppo::Rng;
using ppo::Tape;
using ppo::Var;

using helpers::Build;
using helpers::check_gradients;
using helpers::kMargin;
using helpers::point_text;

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

}  // namespace

// =================================================================================================
// The fast layer kernels (ppo.hpp 2.3, appendix E) against the plain versions they replace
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
    // The form a WebAssembly build takes for a wide layer (layer_forward_by_parity, in blocks of 16
    // outputs and a rest, as layer_forward does there), run here: this build's layer_forward bits.
    if constexpr (Out >= 8 && In >= 8) {
        constexpr int block = 16, whole = Out - Out % block;
        std::array<double, Out> by_parity{};
        for (int o = 0; o < whole; o += block) ppo::layer_forward_by_parity<block, In, Out>(W + o, b + o, x.data(), by_parity.data() + o);
        if constexpr (Out % block != 0) ppo::layer_forward_by_parity<Out % block, In, Out>(W + whole, b + whole, x.data(), by_parity.data() + whole);
        for (int o = 0; o < Out; ++o) EXPECT_EQ(by_parity[std::size_t(o)], fast[std::size_t(o)]) << In << "x" << Out << " forward by parity, output " << o;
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
    check_layer_kernels<40, 16>(64);    // the minibatch input gradient: 40 inputs (5 blocks of 8), 5 rows (a rest)
    check_layer_kernels<128, 64>(65);
    check_layer_kernels<1, 1>(60);
}

// Through the whole PPO loss: the minibatch path (kept rows, one product per layer at the end)
// gives every gradient bit for bit as the plain path (each sample's rank-1 updates).
template <class Model>
void check_batched_equals_plain(std::uint64_t seed, int batch, ppo::LossSettings batched = {}) {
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
        // The old policy near the current one, so that some ratios fall outside the clip range and some inside.
        std::array<double, Model::Policy::actor_outputs> outputs{};
        fast->actor_outputs(&obs[std::size_t(k * Model::obs_dim)], outputs.data());
        old_log_probs[std::size_t(k)] = Model::Policy::log_prob(outputs.data(), fast->own_params(), &actions[std::size_t(k * Model::action_size)]) +
                                        0.2 * rng.normal();
        advantages[std::size_t(k)] = rng.normal();
        returns[std::size_t(k)] = rng.normal();
        old_values[std::size_t(k)] = rng.normal();
    }
    const ppo::Minibatch mb{batch, indices.data(), obs.data(), actions.data(), old_log_probs.data(), advantages.data(), returns.data(), old_values.data()};
    ppo::LossSettings unbatched = batched;
    unbatched.batched_layers = false;
    fast->reserve_minibatch(batch);
    const ppo::LossStats a = ppo::loss_and_gradients(*fast, mb, batched);
    const ppo::LossStats b = ppo::loss_and_gradients(*plain, mb, unbatched);
    EXPECT_EQ(a.loss, b.loss);
    EXPECT_EQ(a.pg_loss, b.pg_loss);
    EXPECT_EQ(a.v_loss, b.v_loss);
    EXPECT_EQ(a.entropy, b.entropy);
    EXPECT_EQ(a.approx_kl, b.approx_kl);
    EXPECT_EQ(a.old_approx_kl, b.old_approx_kl);
    EXPECT_EQ(a.clipfrac, b.clipfrac);
    EXPECT_GT(a.clipfrac, 0.0);  // some ratios are clipped, and
    EXPECT_LT(a.clipfrac, 1.0);  // some are not: both branches of the loss are taken
    int nonzero = 0;
    for (int i = 0; i < Model::num_params; ++i) {
        EXPECT_EQ(fast->grads()[i], plain->grads()[i]) << "parameter " << i;
        nonzero += fast->grads()[i] != 0.0;
    }
    EXPECT_GT(nonzero, Model::num_params / 2);  // not vacuous
}

// The update's fast path (sample_loss_fast: the loss and its backward by hand, from the outputs of
// the minibatch's pass) against the tape's (sample_loss_naive, every layer on the tape), for each
// policy and every switch of the loss that changes its graph.
TEST(FastLayer, MinibatchGradientsEqualThePlainOnesBitForBit) {
    using CartPole = ppo::ActorCritic<ppo::Categorical<2>, ppo::Mlp<4, 2, Activation::Relu, 128>, ppo::Mlp<4, 1, Activation::Relu, 128>>;
    using Pendulum = ppo::ActorCritic<ppo::Gaussian<1>, ppo::Mlp<3, 1, Activation::Tanh, 64, 64>, ppo::Mlp<3, 1, Activation::Tanh, 64, 64>>;
    using Odd = ppo::ActorCritic<ppo::Categorical<3>, ppo::Mlp<5, 3, Activation::Tanh, 9, 13>, ppo::Mlp<5, 1, Activation::Relu, 7>>;
    using TwoTorques = ppo::ActorCritic<ppo::Gaussian<2>, ppo::Mlp<6, 2, Activation::Relu, 16>, ppo::Mlp<6, 1, Activation::Relu, 16>>;
    check_batched_equals_plain<CartPole>(61, 128);
    check_batched_equals_plain<Pendulum>(62, 64);
    check_batched_equals_plain<Odd>(63, 37);
    check_batched_equals_plain<TwoTorques>(64, 40);
    ppo::LossSettings other;  // the other side of every switch, and coefficients that are not 1 or 0.5
    other.clip_value_loss = false;
    other.normalize_advantages = false;
    other.advantage_std_unbiased = false;
    other.clip_range = 0.1;
    other.value_coef = 0.7;
    other.entropy_coef = 0.03;
    check_batched_equals_plain<CartPole>(65, 128, other);
    check_batched_equals_plain<TwoTorques>(66, 40, other);
    ppo::LossSettings no_entropy;  // entropy_coef 0: the tape skips the entropy's nodes
    no_entropy.entropy_coef = 0.0;
    check_batched_equals_plain<Odd>(67, 37, no_entropy);
    check_batched_equals_plain<Pendulum>(68, 64, no_entropy);
}
