// Orthogonal initialization (ppo.hpp section 3), as torch.nn.init.orthogonal_ defines it: the
// weights have orthonormal rows or columns times the gain, they are the Q of the QR decomposition
// of a Gaussian matrix with R's diagonal positive, the biases are 0, and each layer gets the gain
// configured (sqrt(2) hidden, the last-layer scale at the output), down to Agent<Config>.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "ppo.hpp"

namespace {

using ppo::Activation;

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
    auto agent = std::make_unique<ppo::Agent<OrthogonalConfig>>(9);
    const double* p = agent->model.params();
    expect_orthogonal_layers<Model::Actor>(p + Model::actor_offset, 0.01, "actor");
    expect_orthogonal_layers<Model::Critic>(p + Model::critic_offset, 1.0, "critic");
    EXPECT_EQ(p[Model::own_offset], -0.5) << "log_std";

    // Off, it is PyTorch's default: weights and biases uniform in +-1/sqrt(fan_in), so biases are not 0.
    auto uniform = std::make_unique<ppo::Agent<UniformConfig>>(9);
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
