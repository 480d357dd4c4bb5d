// networks_test.cpp: the multilayer perceptrons of ppo.hpp section 3 and their orthogonal
// initialization (appendix F).
//
// (a) Mlp<...>: its sizes, its forward against a naive one read straight from the documented
//     layout, and its tape forward's gradients against central differences (as autograd_test.cpp
//     checks each op), for tanh, relu and linear networks of one to three hidden layers.
// (b) Orthogonal initialization, as torch.nn.init.orthogonal_ defines it: the weights have
//     orthonormal rows or columns times the gain, they are the Q of the QR decomposition of a
//     Gaussian matrix with R's diagonal positive, the biases are 0, and each layer gets the gain
//     configured (sqrt(2) hidden, the last-layer scale at the output), down to Agent<Config>.
#include <gtest/gtest.h>

#include "ppo.hpp"
#include "test_helpers.hpp"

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
using helpers::central_differences;
using helpers::kGradTol;
using helpers::kMargin;
using helpers::near_rel;

// ---- (a) the networks -----------------------------------------------------------------------------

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

// ---- (b) orthogonal initialization ---------------------------------------------------------------

// Largest |(M M^T or M^T M) - gain^2 I| over the Gram matrix of the smaller side of a
// rows x cols matrix M (row-major): orthonormal columns when rows >= cols, else orthonormal rows.
double orthonormality_error(const double* m, int rows, int cols, double gain) {
    const bool tall = rows >= cols;
    const int n = tall ? cols : rows, len = tall ? rows : cols;
    auto at = [&](int vector, int k) { return tall ? m[k * cols + vector] : m[vector * cols + k]; };
    double worst = 0.0;
    for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
            double s = 0.0;
            for (int k = 0; k < len; ++k) s += at(a, k) * at(b, k);
            worst = std::max(worst, std::fabs(s - (a == b ? gain * gain : 0.0)));
        }
    return worst;
}

// The shapes the programs use (64 x 4, 64 x 64, 2 x 64, 1 x 64, 64 x 3) and a few others.
TEST(OrthogonalInit, RowsOrColumnsAreOrthonormalTimesTheGain) {
    const std::vector<std::array<int, 2>> shapes{{64, 4}, {4, 64}, {64, 64}, {2, 64}, {1, 64}, {64, 3}, {128, 128}, {5, 5}, {1, 1}};
    ppo::Rng rng(11);
    for (const auto& shape : shapes)
        for (double gain : {1.0, std::sqrt(2.0), 0.01}) {
            const int rows = shape[0], cols = shape[1];
            std::vector<double> w(std::size_t(rows * cols));
            ppo::orthogonal_matrix(rows, cols, gain, rng, w.data());
            EXPECT_LT(orthonormality_error(w.data(), rows, cols, gain), 1e-12 * gain * gain)
                << rows << " x " << cols << ", gain " << gain;
        }
}

// To rounding, not merely to 1e-12: one pass of Gram-Schmidt gets 64 x 64 matrices orthonormal only
// to about 1e-13 (2e-12 at worst in 200 of them); the second pass brings that to 1e-15.
TEST(OrthogonalInit, OrthonormalToRoundingThanksToTheSecondPass) {
    ppo::Rng rng(2);
    double worst = 0.0;
    for (int trial = 0; trial < 20; ++trial) {
        std::vector<double> w(64 * 64);
        ppo::orthogonal_matrix(64, 64, 1.0, rng, w.data());
        worst = std::max(worst, orthonormality_error(w.data(), 64, 64, 1.0));
    }
    EXPECT_LT(worst, 1e-14);
}

// Orthonormal alone does not make it PyTorch's: its Q is the one of the Gaussian matrix's QR, with
// R's diagonal positive (torch.nn.init.orthogonal_ multiplies Q's columns by the signs of R's
// diagonal). Then R = Q^T A, A the Gaussian matrix taken the tall way round, is upper triangular
// with a positive diagonal, which pins Q down uniquely.
TEST(OrthogonalInit, IsTheQOfTheGaussianMatrixWithRsDiagonalPositive) {
    for (const auto& shape : std::vector<std::array<int, 2>>{{64, 4}, {4, 64}, {64, 64}, {1, 64}, {7, 3}}) {
        const int rows = shape[0], cols = shape[1];
        ppo::Rng rng(5), same(5);
        std::vector<double> w(std::size_t(rows * cols)), g(std::size_t(rows * cols));
        ppo::orthogonal_matrix(rows, cols, 1.0, rng, w.data());
        for (double& z : g) z = same.normal();  // the Gaussian matrix, drawn row after row as torch fills it
        EXPECT_EQ(rng.state, same.state) << "orthogonal_matrix draws rows * cols normals";
        const bool tall = rows >= cols;
        const int n = tall ? cols : rows, len = tall ? rows : cols;
        auto column = [&](const std::vector<double>& m, int j, int k) { return tall ? m[std::size_t(k * cols + j)] : m[std::size_t(j * cols + k)]; };
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b) {
                double r = 0.0;  // R[a][b] = q_a . a_b
                for (int k = 0; k < len; ++k) r += column(w, a, k) * column(g, b, k);
                if (a > b) {
                    EXPECT_NEAR(r, 0.0, 1e-12) << rows << " x " << cols << ": R[" << a << "][" << b << "]";
                } else if (a == b) {
                    EXPECT_GT(r, 0.0) << rows << " x " << cols << ": R's diagonal at " << a;
                }
            }
    }
}

// One layer of an Mlp, in PyTorch's layout W[out][in] (ours is W[in][out]), and its biases.
template <class Net>
std::vector<double> torch_weights(const double* params, int layer) {
    const int in = Net::widths[layer], out = Net::widths[layer + 1];
    const double* w = params + Net::offsets[layer];
    std::vector<double> t(std::size_t(out * in));
    for (int o = 0; o < out; ++o)
        for (int i = 0; i < in; ++i) t[std::size_t(o * in + i)] = w[i * out + o];
    return t;
}

template <class Net>
void expect_orthogonal_layers(const double* params, double last_gain, const char* what) {
    for (int l = 0; l < Net::num_layers; ++l) {
        const int in = Net::widths[l], out = Net::widths[l + 1];
        const double gain = l + 1 == Net::num_layers ? last_gain : std::sqrt(2.0);
        const std::vector<double> w = torch_weights<Net>(params, l);
        EXPECT_LT(orthonormality_error(w.data(), out, in, gain), 1e-12 * gain * gain) << what << " layer " << l << ", gain " << gain;
        // The gain is this one and no other: a row (or column) has length gain exactly.
        double first = 0.0;
        for (int k = 0; k < (out >= in ? out : in); ++k) {
            const double x = out >= in ? w[std::size_t(k * in)] : w[std::size_t(k)];
            first += x * x;
        }
        EXPECT_NEAR(std::sqrt(first), gain, 1e-12 * gain) << what << " layer " << l;
        const double* b = params + Net::offsets[l] + in * out;
        for (int o = 0; o < out; ++o) EXPECT_EQ(b[o], 0.0) << what << " layer " << l << " bias " << o;
    }
}

TEST(OrthogonalInit, MlpGivesHiddenLayersSqrt2AndTheLastItsGain) {
    using Net = ppo::Mlp<4, 2, Activation::Tanh, 64, 64>;
    std::vector<double> params(Net::num_params, 1.0);
    ppo::Rng rng(3);
    Net::initialize_orthogonal(params.data(), rng, 0.01);
    expect_orthogonal_layers<Net>(params.data(), 0.01, "Mlp<4, 2, tanh, 64, 64>");
}

// ppo_pendulum.cpp's cleanrl preset's shapes, through a configuration: Agent<Config> must use
// the configured switch and gains (0.01 for the actor, 1 for the critic) and leave log_std alone.
struct OrthogonalConfig : ppo::ContinuousDefaults {
    using Env = ppo::Pendulum;
    using Actor = ppo::Mlp<3, 1, Activation::Tanh, 64, 64>;
    using Critic = ppo::Mlp<3, 1, Activation::Tanh, 64, 64>;
    using Policy = ppo::Gaussian<1>;
    static constexpr double initial_log_std = -0.5;
    static constexpr long long total_steps = 2048;
    static constexpr int eval_every_updates = 1, periodic_eval_episodes = 1, log_every_episodes = 100;
};

struct UniformConfig : OrthogonalConfig {
    static constexpr bool orthogonal_init = false;
};

TEST(OrthogonalInit, AgentUsesTheConfiguredSwitchAndGains) {
    using Model = ppo::ModelOf<OrthogonalConfig>;
    auto agent = std::make_unique<ppo_test::Agent<OrthogonalConfig>>(9);
    const double* p = agent->model.params();
    expect_orthogonal_layers<Model::Actor>(p + Model::actor_offset, 0.01, "actor");
    expect_orthogonal_layers<Model::Critic>(p + Model::critic_offset, 1.0, "critic");
    EXPECT_EQ(p[Model::own_offset], -0.5) << "log_std";

    // Off, it is PyTorch's default: weights and biases uniform in +-1/sqrt(fan_in), so biases are not 0.
    auto uniform = std::make_unique<ppo_test::Agent<UniformConfig>>(9);
    const double* u = uniform->model.params();
    const double* b = u + Model::actor_offset + Model::Actor::offsets[0] + 3 * 64;
    int zeros = 0;
    for (int o = 0; o < 64; ++o) {
        zeros += b[o] == 0.0;
        EXPECT_LE(std::fabs(b[o]), 1.0 / std::sqrt(3.0));
    }
    EXPECT_EQ(zeros, 0);
}

}  // namespace
