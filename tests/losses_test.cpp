// losses_test.cpp: the PPO update of ppo.hpp sections 5 and 8 to 10: the actor-critic's
// parameter layout, the whole clipped loss and its gradients, gradient clipping, and the
// RLtools variants of the advantages (8), the loss (9) and Adam (10) that --preset rltools uses.
//
// The loss is checked twice over: its value against the loss computed from its definition on plain
// arrays, and every gradient against central differences of the whole loss (as autograd_test.cpp
// checks each op), with and without value clipping and advantage normalization. GAE and a whole
// minibatch update with Adam are also checked against Python's numbers, in vectors_test.cpp.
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

using helpers::kGradTol;
using helpers::kStep;
using helpers::near_rel;
using helpers::SmallPendulum;

// ---- the whole PPO loss ---------------------------------------------------------------------------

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

// ---- gradient clipping ----------------------------------------------------------------------------

// Gradient clipping as torch.nn.utils.clip_grad_norm_ does it, on its own (one reference vector
// exercised it before, issue 20): above the limit every gradient is scaled by max_norm / (norm +
// 1e-6), so the direction is kept and the new norm is just under the limit; at or under it, and
// with max_norm 0 (off), nothing changes; the norm before clipping is returned either way.
TEST(GradientClipping, ScalesDownAboveTheLimitOnlyAndKeepsTheDirection) {
    ppo::Rng rng(91);
    for (int trial = 0; trial < 50; ++trial) {
        std::vector<double> g(37);
        for (double& x : g) x = rng.normal() * (trial % 5 + 1);
        double sum_sq = 0;
        for (double x : g) sum_sq += x * x;
        const double norm = std::sqrt(sum_sq);
        for (double max_norm : {norm * 0.25, norm * 0.999, norm * 1.001, norm * 2.0, 0.0}) {
            std::vector<double> c = g;
            EXPECT_EQ(ppo::clip_gradients(c.data(), int(c.size()), max_norm), norm);
            if (max_norm > 0.0 && max_norm < norm) {
                const double scale = max_norm / (norm + 1e-6);
                double clipped_sq = 0;
                for (std::size_t i = 0; i < c.size(); ++i) {
                    EXPECT_EQ(c[i], g[i] * scale) << i;
                    clipped_sq += c[i] * c[i];
                }
                EXPECT_LT(std::sqrt(clipped_sq), max_norm);
                EXPECT_GT(std::sqrt(clipped_sq), max_norm * (1 - 1e-6));
            } else {
                EXPECT_EQ(c, g) << "max_norm " << max_norm << ", norm " << norm;
            }
        }
    }
}

// ---- RLtools' settings (ppo_pendulum --preset rltools) -----------------------------------------------

// obs_stats_warmup_rollouts: the statistics come from one rollout of the initial policy before
// training, and stay frozen. After an update they still hold exactly that rollout's
// num_envs * num_steps observations (plus Gymnasium's prior weight of 1e-4), and every environment
// has started a fresh episode after the warm-up.
struct WarmedUpPendulum : SmallPendulum {
    static constexpr long long total_steps = 2048;  // one rollout of 4 x 512
    static constexpr int obs_stats_warmup_rollouts = 1;
    static constexpr bool normalize_rewards = false;
};

TEST(RLtoolsSettings, ObservationStatisticsComeFromTheWarmUpAndStayFrozen) {
    using C = WarmedUpPendulum;
    auto agent = std::make_unique<ppo_test::Agent<C>>(3);
    auto trainer = std::make_unique<ppo_test::Trainer<C>>(*agent, 3);
    ppo::TrainOptions options;
    options.seed = 3;
    options.total_steps = C::total_steps;
    options.early_stop = false;
    options.quiet = true;
    const ppo::TrainResult result = trainer->train(options);
    EXPECT_EQ(result.updates, 1);
    EXPECT_EQ(result.env_steps, 2048);  // the warm-up's steps are not training's
    EXPECT_TRUE(agent->stats_frozen);
    EXPECT_DOUBLE_EQ(agent->obs_stats.count, C::num_envs * C::num_steps + 1e-4);
    // The statistics are the warm-up's: a real spread of the angle's cosine, not the prior's 1.
    EXPECT_GT(agent->obs_stats.var[0], 0.05);
    EXPECT_LT(agent->obs_stats.var[0], 0.95);
    // Fresh episodes after the warm-up: 512 steps per environment end 2 episodes each (at steps
    // 200 and 400), not 3 as episodes that went on from the warm-up's step 512 would (88, 288, 488).
    EXPECT_EQ(result.episodes, 4 * 2);
}

// advantage_std_unbiased = false divides the advantages' spread by n, not n - 1: with the ratio at 1
// and no value or entropy term, every actor gradient grows by exactly sqrt(n / (n - 1)).
TEST(RLtoolsSettings, AdvantageSpreadOverNScalesThePolicyGradient) {
    using Model = ppo::ModelOf<SmallPendulum>;
    auto model = std::make_unique<Model>();
    ppo::Rng rng(11);
    model->initialize(rng, 1.0, 1.0, 0.0);
    constexpr int n = 4;
    model->reserve_minibatch(n);
    std::vector<double> obs, actions, log_probs, advantages = {1.0, -2.0, 0.5, 3.0}, returns(n, 0.0), values(n, 0.0);
    for (int k = 0; k < n; ++k) {
        const std::array<double, 3> o = {std::cos(0.7 * k), std::sin(0.7 * k), 0.3 * k - 0.5};
        obs.insert(obs.end(), o.begin(), o.end());
        double a = 0;
        log_probs.push_back(ppo::select_action(*model, o.data(), rng, &a).log_prob);  // ratio 1
        actions.push_back(a);
    }
    const std::vector<int> indices = {0, 1, 2, 3};
    const ppo::Minibatch batch{n, indices.data(), obs.data(), actions.data(), log_probs.data(),
                               advantages.data(), returns.data(), values.data()};
    ppo::LossSettings settings;
    settings.value_coef = 0.0;
    settings.entropy_coef = 0.0;
    settings.clip_value_loss = false;
    ppo::loss_and_gradients(*model, batch, settings);
    const std::vector<double> unbiased(model->grads(), model->grads() + Model::critic_offset);
    settings.advantage_std_unbiased = false;
    ppo::loss_and_gradients(*model, batch, settings);
    const double factor = std::sqrt(double(n) / double(n - 1));
    int nonzero = 0;
    for (int i = 0; i < Model::critic_offset; ++i) {
        if (unbiased[std::size_t(i)] == 0.0) continue;
        ++nonzero;
        EXPECT_NEAR(model->grads()[i] / unbiased[std::size_t(i)], factor, 1e-6) << "parameter " << i;
    }
    EXPECT_GT(nonzero, 10);
}

// bootstrap_truncated = false (RLtools' GAE): the step the time limit cut gets advantage 0 and its
// own value as target, and the step before it builds on that 0 with V(s) of the cut step.
TEST(RLtoolsSettings, ATruncatedStepGetsNoAdvantageWithoutBootstrap) {
    const double rewards[4] = {-1.0, -2.0, -3.0, -4.0}, values[4] = {-5.0, -6.0, -7.0, -8.0};
    const std::uint8_t terminated[4] = {0, 0, 0, 0}, truncated[4] = {0, 1, 0, 0};
    const double bootstrap[4] = {0.0, -100.0, 0.0, 0.0};
    const double gamma = 0.9, lambda = 0.95, last_value = -9.0;
    double adv[4], ret[4], adv_boot[4], ret_boot[4];
    ppo::compute_advantages(4, rewards, values, terminated, truncated, bootstrap, last_value, gamma, lambda, adv, ret, false);
    ppo::compute_advantages(4, rewards, values, terminated, truncated, bootstrap, last_value, gamma, lambda, adv_boot, ret_boot);
    EXPECT_EQ(adv[1], 0.0);
    EXPECT_EQ(ret[1], values[1]);
    EXPECT_DOUBLE_EQ(adv[0], rewards[0] + gamma * values[1] - values[0]);
    EXPECT_DOUBLE_EQ(adv_boot[1], rewards[1] + gamma * bootstrap[1] - values[1]);  // the default bootstraps
    for (int t = 2; t < 4; ++t) EXPECT_EQ(adv[t], adv_boot[t]) << "step " << t << ", after the cut, is not affected";
}

// adam_eps_sqrt: RLtools floors the corrected second moment at eps_sqrt before the square root.
// A first step on a gradient of 1e-6 moves a parameter by lr * g / (sqrt(max(g^2, 1e-8)) + eps):
// a hundredth of lr, where PyTorch's Adam (eps_sqrt 0) moves it by nearly lr.
TEST(RLtoolsSettings, AdamFloorsTheSecondMomentWithEpsSqrt) {
    const double g[1] = {1e-6}, lr = 1e-3;
    ppo::Adam<1> floored, plain;
    floored.eps = plain.eps = 1e-8;
    floored.eps_sqrt = 1e-8;
    double p_floored[1] = {0.0}, p_plain[1] = {0.0};
    floored.step(p_floored, g, 1, lr, lr);
    plain.step(p_plain, g, 1, lr, lr);
    EXPECT_NEAR(p_floored[0], -lr * 1e-6 / (1e-4 + 1e-8), 1e-12);
    EXPECT_NEAR(p_plain[0], -lr * 1e-6 / (1e-6 + 1e-8), 1e-12);
}

}  // namespace
