// Continuous control: the running normalization against a two-pass computation, a short seeded
// Pendulum run against a random policy, and a checkpoint that carries the observation statistics.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "ppo.hpp"

namespace {

using ppo::Activation;

// A small, quick Pendulum configuration: the shape of ppo_pendulum.cpp's, scaled down.
struct SmallPendulum : ppo::ContinuousDefaults {
    using Env = ppo::Pendulum;
    using Actor = ppo::Mlp<3, 1, Activation::Relu, 32, 32>;
    using Critic = ppo::Mlp<3, 1, Activation::Relu, 32, 32>;
    using Policy = ppo::Gaussian<1>;
    static constexpr bool scale_actions = true;
    static constexpr double initial_log_std = 0.69314718055994531;
    static constexpr double actor_last_layer_scale = 1.0;
    static constexpr bool orthogonal_init = false;
    static constexpr long long total_steps = 40960;
    static constexpr int num_envs = 4, num_steps = 512;
    static constexpr double gamma = 0.9;
    static constexpr int update_epochs = 4, num_minibatches = 8;
    static constexpr bool clip_value_loss = false;
    static constexpr double max_grad_norm = 0.0;
    static constexpr double learning_rate_actor = 1e-3, learning_rate_critic = 1e-3;
    static constexpr bool anneal_lr = false;
    static constexpr double adam_eps = 1e-8;
    static constexpr int eval_every_updates = 1, periodic_eval_episodes = 1, log_every_episodes = 100;
};

// ---- normalization ---------------------------------------------------------------------------------

// RunningMeanStd starts from Gymnasium's prior (mean 0, variance 1, weight 1e-4) and merges one
// sample at a time. A two-pass computation over the prior and the data must give the same numbers.
TEST(Normalization, RunningStatisticsMatchTwoPass) {
    constexpr int dim = 3, n = 5000;
    ppo::Rng rng(42);
    std::vector<std::array<double, dim>> data(n);
    for (auto& x : data) x = {rng.normal() * 3.0 + 5.0, rng.uniform(-1, 1), rng.normal() * 0.01 - 2.0};

    ppo::RunningMeanStd<dim> running;
    for (const auto& x : data) running.update(x.data());

    const double prior = 1e-4;
    EXPECT_DOUBLE_EQ(running.count, prior + n);
    for (int i = 0; i < dim; ++i) {
        double sum = 0;
        for (const auto& x : data) sum += x[std::size_t(i)];
        const double mean = sum / (prior + n);  // the prior's mean is 0
        double m2 = prior * (1.0 + mean * mean);  // the prior's variance 1, about the joint mean
        for (const auto& x : data) m2 += (x[std::size_t(i)] - mean) * (x[std::size_t(i)] - mean);
        const double var = m2 / (prior + n);
        EXPECT_NEAR(running.mean[std::size_t(i)], mean, 1e-12 * std::max(1.0, std::abs(mean))) << "dimension " << i;
        EXPECT_NEAR(running.var[std::size_t(i)], var, 1e-10 * var) << "dimension " << i;
    }
}

TEST(Normalization, ObservationsAreNormalizedClippedAndFrozenAtEvaluation) {
    ppo::Agent<SmallPendulum> agent(3);
    ppo::Rng rng(5);
    for (int k = 0; k < 2000; ++k) {
        const std::array<double, 3> raw{rng.normal() * 2 + 1, rng.normal() * 0.5, rng.normal() * 4 - 3};
        agent.prepare(raw, true);
    }
    const auto stats_before = agent.obs_stats;
    const std::array<double, 3> probe{1.0, 0.0, -3.0};
    const auto z = agent.prepare(probe, false);  // update = false: the statistics do not move
    EXPECT_EQ(agent.obs_stats.count, stats_before.count);
    for (int i = 0; i < 3; ++i) {
        const double expect = (probe[std::size_t(i)] - stats_before.mean[std::size_t(i)]) /
                              std::sqrt(stats_before.var[std::size_t(i)] + 1e-8);
        EXPECT_NEAR(z[std::size_t(i)], expect, 1e-12);
    }
    const auto far = agent.prepare({1e6, -1e6, 0.0}, false);
    EXPECT_EQ(far[0], SmallPendulum::obs_clip);
    EXPECT_EQ(far[1], -SmallPendulum::obs_clip);
    agent.stats_frozen = true;  // what evaluate() sets: even update = true changes nothing
    agent.prepare(probe, true);
    EXPECT_EQ(agent.obs_stats.count, stats_before.count);
}

// NormalizeReward: each reward divided by the running standard deviation of the discounted
// return (reset only by a termination), computed here the slow way, from all returns so far.
TEST(Normalization, RewardScalingMatchesGymnasiumsRule) {
    constexpr double gamma = 0.9, clip = 10.0;
    ppo::RewardScaler<2> scaler;
    ppo::Rng rng(8);
    std::array<double, 2> g{};
    std::vector<double> returns;  // every discounted return seen so far, both environments
    for (int t = 0; t < 300; ++t) {
        for (int e = 0; e < 2; ++e) {
            const double reward = rng.normal() * 3.0 - 1.0;
            const bool terminated = rng.uniform() < 0.05;  // a time limit is not passed: it never resets G
            g[std::size_t(e)] = g[std::size_t(e)] * gamma * (terminated ? 0.0 : 1.0) + reward;
            returns.push_back(g[std::size_t(e)]);
            const double prior = 1e-4, n = prior + double(returns.size());
            double sum = 0;
            for (double r : returns) sum += r;
            const double mean = sum / n;
            double m2 = prior * (1.0 + mean * mean);
            for (double r : returns) m2 += (r - mean) * (r - mean);
            const double expect = std::clamp(reward / std::sqrt(m2 / n + 1e-8), -clip, clip);
            EXPECT_NEAR(scaler.scale(e, reward, terminated, gamma, clip), expect, 1e-10 * std::max(1.0, std::abs(expect)))
                << "step " << t << " env " << e;
        }
    }
    // A reward far beyond the returns seen so far is clipped.
    ppo::RewardScaler<1> fresh;
    EXPECT_EQ(fresh.scale(0, 1e6, false, gamma, clip), clip);
}

// ---- actions -----------------------------------------------------------------------------------------

TEST(Actions, ScaledContinuousActionsAreClippedThenStretchedToTheBounds) {
    const double cases[][2] = {{0.0, 0.0}, {0.5, 1.0}, {-1.0, -2.0}, {3.7, 2.0}, {-12.0, -2.0}};
    for (const auto& c : cases) {
        const auto out = ppo::Agent<SmallPendulum>().env_action(&c[0]);
        EXPECT_DOUBLE_EQ(out[0], c[1]) << "policy action " << c[0];
    }
}

// ---- training ----------------------------------------------------------------------------------------

double random_policy_return(int episodes) {
    ppo::Pendulum env;
    ppo::Rng rng(99);
    double total = 0;
    for (int e = 0; e < episodes; ++e) {
        env.reset(1000 + std::uint64_t(e));
        for (;;) {
            const double torque = rng.uniform(-2.0, 2.0);
            const auto step = env.step(&torque);
            total += step.reward;
            if (step.terminated || step.truncated) break;
        }
    }
    return total / episodes;
}

struct TrainedPendulum {
    std::unique_ptr<ppo::Agent<SmallPendulum>> agent;
    ppo::TrainResult result;
};

TrainedPendulum train_small(std::uint64_t seed) {
    TrainedPendulum out{std::make_unique<ppo::Agent<SmallPendulum>>(seed), {}};
    auto trainer = std::make_unique<ppo::Trainer<SmallPendulum>>(*out.agent, seed);
    ppo::TrainOptions options;
    options.seed = seed;
    options.total_steps = SmallPendulum::total_steps;
    options.early_stop = false;
    options.quiet = true;
    out.result = trainer->train(options);
    return out;
}

TEST(PendulumTraining, ShortRunBeatsARandomPolicy) {
    const double random_mean = random_policy_return(50);
    TrainedPendulum run = train_small(1);
    EXPECT_EQ(run.result.env_steps, SmallPendulum::total_steps);
    EXPECT_FALSE(run.result.diverged);
    const ppo::EvalResult eval = ppo::evaluate(*run.agent, 50, 777);
    // A random policy scores about -1200; 40k steps of PPO do not solve Pendulum but score -200
    // to -480 (seeds 1 to 6, measured), far better than chance.
    EXPECT_GT(eval.mean, random_mean + 500.0) << "random " << random_mean << ", trained " << eval.mean;
}

// --stats' policy_std is the Gaussian's std after each update: the last row is the trained agent's.
TEST(PendulumTraining, StatisticsGiveThePolicysStd) {
    TrainedPendulum run = train_small(2);
    using Model = ppo::Agent<SmallPendulum>::Model;
    ASSERT_EQ(run.result.update_log.size(), std::size_t(run.result.updates));
    const double log_std = run.agent->model.params()[Model::own_offset];
    EXPECT_DOUBLE_EQ(run.result.update_log.back().policy_std, std::exp(log_std));
    EXPECT_NE(run.result.update_log.front().policy_std, run.result.update_log.back().policy_std) << "the std should move";
}

TEST(PendulumTraining, SameSeedSameRun) {
    TrainedPendulum a = train_small(2), b = train_small(2);
    using Model = ppo::ModelOf<SmallPendulum>;
    for (int i = 0; i < Model::num_params; ++i) ASSERT_EQ(a.agent->model.params()[i], b.agent->model.params()[i]) << "parameter " << i;
    EXPECT_EQ(a.agent->obs_stats.mean, b.agent->obs_stats.mean);
    EXPECT_EQ(a.agent->obs_stats.var, b.agent->obs_stats.var);
    ASSERT_EQ(a.result.curve.size(), b.result.curve.size());
    for (std::size_t k = 0; k < a.result.curve.size(); ++k) EXPECT_EQ(a.result.curve[k].episode_return, b.result.curve[k].episode_return);
}

TEST(PendulumTraining, SavedAndLoadedAgentEvaluatesIdentically) {
    TrainedPendulum run = train_small(3);
    const std::string path = (std::filesystem::path(::testing::TempDir()) / "pendulum_roundtrip.ckpt").string();
    ASSERT_EQ(ppo::save_agent(*run.agent, path), "");
    ppo::Agent<SmallPendulum> loaded(12345);  // other initial parameters, empty statistics
    const ppo::LoadResult status = ppo::load_agent(loaded, path);
    ASSERT_EQ(status.status, ppo::LoadStatus::Ok) << status.message;
    EXPECT_EQ(loaded.obs_stats.mean, run.agent->obs_stats.mean);
    EXPECT_EQ(loaded.obs_stats.var, run.agent->obs_stats.var);
    EXPECT_EQ(loaded.obs_stats.count, run.agent->obs_stats.count);
    const ppo::EvalResult original = ppo::evaluate(*run.agent, 10, 31);
    const ppo::EvalResult reloaded = ppo::evaluate(loaded, 10, 31);
    EXPECT_EQ(original.mean, reloaded.mean);
    EXPECT_EQ(original.std, reloaded.std);
    std::remove(path.c_str());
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
    auto agent = std::make_unique<ppo::Agent<C>>(3);
    auto trainer = std::make_unique<ppo::Trainer<C>>(*agent, 3);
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

// ---- time limits are not failures -------------------------------------------------------------------
// Pendulum never terminates; its 200-step limit truncates. After one rollout of 256 steps per
// environment, replayed here from the same seeds and the stored actions: no step is marked
// terminated; step 199 of each environment is truncated and bootstrapped from the value of the
// observation the episode was cut at (not the next episode's first); and the reward scaler's
// running return goes on through the truncation (only a termination resets it, as Gymnasium's).
struct TruncatingPendulum : SmallPendulum {
    static constexpr long long total_steps = 1024;
    static constexpr int num_envs = 4, num_steps = 256, update_epochs = 1, num_minibatches = 4;
    static constexpr bool normalize_observations = false;  // the networks see the raw observation
    static constexpr bool normalize_rewards = true;
};

TEST(PendulumTraining, ATimeLimitIsATruncationNotATermination) {
    using C = TruncatingPendulum;
    constexpr std::uint64_t seed = 5;
    const auto before = std::make_unique<ppo::Agent<C>>(seed);  // the parameters the rollout used
    auto agent = std::make_unique<ppo::Agent<C>>(seed);
    auto trainer = std::make_unique<ppo::Trainer<C>>(*agent, seed);
    ppo::TrainOptions options;
    options.seed = seed;
    options.total_steps = C::num_envs * C::num_steps;  // one rollout, one update
    options.early_stop = false;
    options.quiet = true;
    trainer->train(options);
    const auto& memory = trainer->memory;

    ppo::RewardScaler<C::num_envs> scaler;
    std::array<ppo::Pendulum, C::num_envs> envs;
    std::array<double, C::num_envs * C::num_steps> raw_reward{};
    for (int e = 0; e < C::num_envs; ++e) envs[std::size_t(e)].reset(seed * 1000 + std::uint64_t(e));
    for (int t = 0; t < C::num_steps; ++t)
        for (int e = 0; e < C::num_envs; ++e) {
            const int slot = memory.slot(e, t);
            auto& env = envs[std::size_t(e)];
            const auto action = agent->env_action(&memory.actions[std::size_t(slot)]);
            const ppo::StepResult<3> step = env.step(action.data());
            raw_reward[std::size_t(slot)] = step.reward;
            EXPECT_EQ(memory.terminated[std::size_t(slot)], 0) << "env " << e << " step " << t << ": a time limit is not a termination";
            EXPECT_EQ(memory.truncated[std::size_t(slot)], t == 199 ? 1 : 0) << "env " << e << " step " << t;
            // The scaler sees each reward in the trainer's order and is told only of terminations.
            const double scaled = scaler.scale(e, step.reward, false, C::gamma, C::reward_clip);
            EXPECT_EQ(memory.rewards[std::size_t(slot)], scaled) << "env " << e << " step " << t << ": reward scaling";
            if (t == 199) {
                const double cut_at = before->model.value(step.observation.data());
                const double next_first = before->model.value(&memory.observations[std::size_t(memory.slot(e, 200) * 3)]);
                EXPECT_EQ(memory.bootstrap_values[std::size_t(slot)], cut_at) << "env " << e << ": bootstrapped from the wrong observation";
                EXPECT_NE(cut_at, next_first);  // the check can tell the two apart
                env.reset();  // the trainer's next episode, from the environment's own generator
            }
        }
}
