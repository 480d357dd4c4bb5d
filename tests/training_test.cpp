// training_test.cpp: training end to end (ppo.hpp section 13) and evaluation (section 14).
//
// A small CartPole configuration learns: after a short seeded run its deterministic policy lasts
// clearly longer than random actions do, measured here on the same environment; runs are
// reproducible bit for bit, and the seed matters; a loss that is not finite stops training and
// keeps the last good agent; the learning rate anneals as CleanRL's; the bookkeeping and the
// statistics of every update agree with the configuration. The rollout's memory marks a step both
// terminated and truncated as a termination, and no two evaluations share a start. A small
// Pendulum run beats a random policy, is reproducible, keeps its statistics through a checkpoint,
// and treats the time limit as a truncation.
#include <gtest/gtest.h>

#include "ppo.hpp"
#include "test_helpers.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

using helpers::bit_identical;
using helpers::lines_of;
using helpers::parameters;
using helpers::SmallPendulum;
using helpers::TinyCartPole;
using helpers::TinyNormalized;
using helpers::train;
using helpers::TrainedRun;

// The mean return of uniformly random actions on CartPole, over `episodes` fresh episodes.
double random_policy_mean(int episodes, std::uint64_t seed) {
    ppo::CartPole env;
    ppo::Rng rng(seed);
    double sum = 0;
    for (int e = 0; e < episodes; ++e) {
        env.reset(seed * 7 + std::uint64_t(e));
        for (;;) {
            const double action = rng.below(2);
            const ppo::StepResult<4> step = env.step(&action);
            sum += step.reward;
            if (step.terminated || step.truncated) break;
        }
    }
    return sum / episodes;
}

constexpr std::uint64_t kEarlyStopSeed = 28;  // see EarlyStopWaitsForTheMargin

// ---- CartPole --------------------------------------------------------------------------------------

TEST(TrainingBaseline, RandomPolicyOnCartPole) {
    const double mean = random_policy_mean(50, 1);
    // Random actions keep the pole up for about 22 steps (a well-known figure for CartPole).
    EXPECT_GT(mean, 12.0);
    EXPECT_LT(mean, 35.0);
}

class TrainingLearns : public testing::TestWithParam<std::uint64_t> {};

TEST_P(TrainingLearns, TrainedPolicyBeatsRandomPolicy) {
    const std::uint64_t seed = GetParam();
    const double random_mean = random_policy_mean(50, seed);
    ppo_test::Agent<TinyCartPole> untrained(seed);
    const double untrained_mean = ppo::evaluate(untrained, 20, 555 + seed).mean;

    const TrainedRun<TinyCartPole> run = train<TinyCartPole>(seed, TinyCartPole::total_steps);
    const ppo::TrainResult& r = run.result;
    EXPECT_FALSE(r.diverged);
    EXPECT_FALSE(r.stopped_early);
    const ppo::EvalResult trained = ppo::evaluate(*run.agent, 20, 555 + seed);
    RecordProperty("random_mean", std::to_string(random_mean));
    RecordProperty("trained_mean", std::to_string(trained.mean));
    std::printf("seed %llu: random policy %.1f, untrained agent %.1f, trained agent %.1f (std %.1f)\n",
                (unsigned long long)seed, random_mean, untrained_mean, trained.mean, trained.std);
    EXPECT_GT(trained.mean, 4.0 * random_mean);
    EXPECT_GT(trained.mean, 2.0 * untrained_mean);
    EXPECT_LE(trained.mean, double(ppo::CartPole::max_episode_steps));

    // The training curve rises: the last 20 episodes last longer than the first 20.
    ASSERT_GE(r.curve.size(), 40u);
    double first = 0, last = 0;
    for (std::size_t i = 0; i < 20; ++i) {
        first += r.curve[i].episode_return / 20;
        last += r.curve[r.curve.size() - 1 - i].episode_return / 20;
    }
    EXPECT_GT(last, 2.0 * first);
}

INSTANTIATE_TEST_SUITE_P(Seeds, TrainingLearns, testing::Values(1u, 2u, 3u));

// The bookkeeping of a run agrees with the configuration and with itself.
TEST(Training, ResultBookkeeping) {
    constexpr long long steps = 5000;  // not a multiple of the batch: rounded up to whole rollouts
    constexpr int batch = TinyCartPole::num_envs * TinyCartPole::num_steps;
    const TrainedRun<TinyCartPole> run = train<TinyCartPole>(4, steps);
    const ppo::TrainResult& r = run.result;
    EXPECT_EQ(r.updates, int((steps + batch - 1) / batch));
    EXPECT_EQ(r.env_steps, (long long)r.updates * batch);
    EXPECT_EQ(r.update_samples, (long long)r.updates * TinyCartPole::update_epochs * batch);  // target_kl is off
    EXPECT_EQ(r.episodes, int(r.curve.size()));
    double finished = 0;  // every CartPole step is worth 1, so finished episodes account for the steps
    for (std::size_t i = 0; i < r.curve.size(); ++i) {
        EXPECT_EQ(r.curve[i].episode, int(i) + 1);
        EXPECT_GE(r.curve[i].episode_return, 1.0);
        EXPECT_LE(r.curve[i].episode_return, 500.0);
        EXPECT_GT(r.curve[i].env_steps, 0);
        EXPECT_LE(r.curve[i].env_steps, r.env_steps);
        if (i > 0) {
            EXPECT_GE(r.curve[i].env_steps, r.curve[i - 1].env_steps);
        }
        finished += r.curve[i].episode_return;
    }
    EXPECT_LE(finished, double(r.env_steps));
    EXPECT_GT(finished, double(r.env_steps - TinyCartPole::num_envs * ppo::CartPole::max_episode_steps));
    EXPECT_GE(r.train_seconds, r.rollout_seconds);
    EXPECT_GE(r.train_seconds, r.update_seconds);
    // Training changed the parameters.
    const ppo_test::Agent<TinyCartPole> initial(4);
    EXPECT_FALSE(bit_identical(parameters(initial), parameters(*run.agent)));
}

TEST(Training, SameSeedIsBitIdentical) {
    const TrainedRun<TinyCartPole> a = train<TinyCartPole>(7, 6000);
    const TrainedRun<TinyCartPole> b = train<TinyCartPole>(7, 6000);
    EXPECT_TRUE(bit_identical(parameters(*a.agent), parameters(*b.agent)));
    ASSERT_EQ(a.result.curve.size(), b.result.curve.size());
    ASSERT_FALSE(a.result.curve.empty());
    for (std::size_t i = 0; i < a.result.curve.size(); ++i) {
        EXPECT_EQ(a.result.curve[i].env_steps, b.result.curve[i].env_steps) << "episode " << i;
        EXPECT_EQ(a.result.curve[i].episode, b.result.curve[i].episode) << "episode " << i;
        EXPECT_EQ(a.result.curve[i].episode_return, b.result.curve[i].episode_return) << "episode " << i;
    }
    EXPECT_EQ(a.result.episodes, b.result.episodes);
    EXPECT_EQ(a.result.updates, b.result.updates);
    const ppo::EvalResult ea = ppo::evaluate(*a.agent, 5, 99);
    const ppo::EvalResult eb = ppo::evaluate(*b.agent, 5, 99);
    EXPECT_EQ(ea.mean, eb.mean);
    EXPECT_EQ(ea.std, eb.std);
}

TEST(Training, NormalizedObservationsAreBitIdenticalToo) {
    const TrainedRun<TinyNormalized> a = train<TinyNormalized>(9, 3000);
    const TrainedRun<TinyNormalized> b = train<TinyNormalized>(9, 3000);
    EXPECT_TRUE(bit_identical(parameters(*a.agent), parameters(*b.agent)));
    EXPECT_EQ(std::memcmp(&a.agent->obs_stats, &b.agent->obs_stats, sizeof a.agent->obs_stats), 0);
    EXPECT_GT(a.agent->obs_stats.count, 1000.0);  // the statistics were updated while training
}

// A learning rate no run could survive: the first Adam step throws the parameters to ~1e300, the
// next loss overflows. Training must stop, say which update, and keep the agent from before it.
struct Diverging : TinyCartPole {
    static constexpr double learning_rate_actor = 1e300;
    static constexpr double learning_rate_critic = 1e300;
};

TEST(Training, NonFiniteLossStopsTrainingAndKeepsTheLastGoodAgent) {
    const std::uint64_t seed = 4;
    const ppo_test::Agent<Diverging> untrained(seed);
    testing::internal::CaptureStderr();
    TrainedRun<Diverging> run = train<Diverging>(seed, 40960);
    const std::string message = testing::internal::GetCapturedStderr();
    EXPECT_TRUE(run.result.diverged);
    EXPECT_EQ(run.result.updates, 1);
    EXPECT_NE(message.find("update 1:"), std::string::npos) << message;
    EXPECT_NE(message.find("not finite"), std::string::npos) << message;
    // The agent is the one from before update 1: the untrained one, bit for bit, and finite.
    const std::vector<double> kept = parameters(*run.agent);
    EXPECT_TRUE(bit_identical(kept, parameters(untrained)));
    for (double p : kept) ASSERT_TRUE(std::isfinite(p));
}

// The same blow-up when it comes on an update's last optimizer step (one epoch of one minibatch):
// the parameters are checked after every step, so the agent kept is still the one from before.
struct DivergingOnTheLastStep : Diverging {
    static constexpr int update_epochs = 1;
    static constexpr int num_minibatches = 1;
};

TEST(Training, BlowUpOnTheLastStepOfAnUpdateKeepsTheLastGoodAgent) {
    const std::uint64_t seed = 4;
    const ppo_test::Agent<DivergingOnTheLastStep> untrained(seed);
    testing::internal::CaptureStderr();
    TrainedRun<DivergingOnTheLastStep> run = train<DivergingOnTheLastStep>(seed, 40960);
    const std::string message = testing::internal::GetCapturedStderr();
    // Update 1's only step makes weights near 1e300: finite, so only update 2's loss shows it.
    EXPECT_TRUE(run.result.diverged);
    EXPECT_EQ(run.result.updates, 2);
    EXPECT_NE(message.find("update 2:"), std::string::npos) << message;
    const std::vector<double> kept = parameters(*run.agent);
    EXPECT_TRUE(bit_identical(kept, parameters(untrained))) << "the agent kept must be the last one whose loss was finite";
    for (double p : kept) ASSERT_TRUE(std::isfinite(p));
}

// And when that step is the very last of training: the final agent is checked on one minibatch.
TEST(Training, BlowUpOnTheVeryLastStepKeepsTheLastGoodAgent) {
    const std::uint64_t seed = 4;
    const ppo_test::Agent<DivergingOnTheLastStep> untrained(seed);
    testing::internal::CaptureStderr();
    TrainedRun<DivergingOnTheLastStep> run = train<DivergingOnTheLastStep>(seed, 1);  // one update
    const std::string message = testing::internal::GetCapturedStderr();
    EXPECT_TRUE(run.result.diverged);
    EXPECT_EQ(run.result.updates, 1);
    EXPECT_NE(message.find("after update 1:"), std::string::npos) << message;
    EXPECT_TRUE(bit_identical(parameters(*run.agent), parameters(untrained)));
}

// CleanRL's annealing: the rate given to Adam falls linearly from the full rate at the first update
// to 1/num_updates of it at the last (never 0). An off-by-one (update instead of update - 1, or
// num_updates - 1) moves every rate and fails here.
TEST(Training, LearningRateAnnealsFromFullToOneOverTheNumberOfUpdates) {
    static_assert(TinyCartPole::anneal_lr, "the test needs an annealed configuration");
    const int num_updates = 4;
    const TrainedRun<TinyCartPole> run = train<TinyCartPole>(3, num_updates * ppo_test::Agent<TinyCartPole>::batch_size);
    ASSERT_EQ(run.result.update_log.size(), std::size_t(num_updates));
    for (int k = 0; k < num_updates; ++k) {
        const double expected = TinyCartPole::learning_rate_actor * double(num_updates - k) / num_updates;
        EXPECT_EQ(run.result.update_log[k].update, k + 1);
        EXPECT_DOUBLE_EQ(run.result.update_log[k].learning_rate_actor, expected) << "update " << k + 1;
        EXPECT_DOUBLE_EQ(run.result.update_log[k].learning_rate_critic, expected) << "update " << k + 1;
    }
}

// The per-update statistics (--stats): one record per update, each a mean over the update's
// minibatches, within the ranges each statistic has; the CSV gives them back to the last bit.
TEST(Training, StatisticsOfEveryUpdate) {
    const TrainedRun<TinyCartPole> run = train<TinyCartPole>(5, 6 * ppo_test::Agent<TinyCartPole>::batch_size);
    const std::vector<ppo::UpdateRecord>& log = run.result.update_log;
    ASSERT_EQ(log.size(), 6u);
    for (const ppo::UpdateRecord& u : log) {
        SCOPED_TRACE("update " + std::to_string(u.update));
        EXPECT_EQ(u.env_steps, u.update * ppo_test::Agent<TinyCartPole>::batch_size);
        EXPECT_GE(u.stats.approx_kl, 0.0);  // (r - 1) - log r >= 0 for every sample
        EXPECT_GE(u.stats.clipfrac, 0.0);
        EXPECT_LE(u.stats.clipfrac, 1.0);
        EXPECT_GT(u.stats.entropy, 0.0);
        EXPECT_LE(u.stats.entropy, std::log(2.0) + 1e-12);  // two actions
        EXPECT_GE(u.stats.v_loss, 0.0);
        EXPECT_GT(u.grad_norm, 0.0);
        EXPECT_LE(u.explained_variance, 1.0);
        EXPECT_EQ(u.policy_std, 0.0);  // categorical: no std
        EXPECT_GT(u.mean_return, 0.0);  // CartPole's rewards are all 1
    }
    const std::vector<std::string> rows = lines_of(ppo::stats_csv_text(log));
    ASSERT_EQ(rows.size(), log.size() + 1);
    EXPECT_EQ(rows[0].substr(0, 15), "update,env_step");
    for (std::size_t k = 0; k < log.size(); ++k) {
        std::vector<double> v;
        std::istringstream in(rows[k + 1]);
        for (std::string cell; std::getline(in, cell, ',');) v.push_back(std::strtod(cell.c_str(), nullptr));
        ASSERT_EQ(v.size(), 15u) << rows[k + 1];
        EXPECT_EQ(v[0], double(log[k].update));
        EXPECT_EQ(v[4], log[k].stats.pg_loss);
        EXPECT_EQ(v[9], log[k].stats.clipfrac);
        EXPECT_EQ(v[14], log[k].mean_return);
    }
}

// Every column of --stats, found by its name in the header, holds its own field: each field of an
// update given a value no other has (a column swapped with another, approx_kl with old_approx_kl
// say, is seen; the test above checks four columns of a real run by position).
TEST(Training, EveryStatisticsColumnHoldsTheFieldItNames) {
    ppo::UpdateRecord u{};
    u.update = 3; u.env_steps = 1536; u.learning_rate_actor = 0.25; u.learning_rate_critic = 0.375;
    u.stats.pg_loss = -1.5; u.stats.v_loss = 2.5; u.stats.entropy = 3.5; u.stats.approx_kl = 4.5; u.stats.old_approx_kl = -5.5;
    u.stats.clipfrac = 0.0625; u.explained_variance = -6.5; u.grad_norm = 7.5; u.policy_std = 8.5; u.mean_value = 9.5; u.mean_return = 10.5;
    const std::map<std::string, double> expected{
        {"update", 3}, {"env_steps", 1536}, {"learning_rate_actor", 0.25}, {"learning_rate_critic", 0.375}, {"pg_loss", -1.5},
        {"v_loss", 2.5}, {"entropy", 3.5}, {"approx_kl", 4.5}, {"old_approx_kl", -5.5}, {"clipfrac", 0.0625},
        {"explained_variance", -6.5}, {"grad_norm", 7.5}, {"policy_std", 8.5}, {"mean_value", 9.5}, {"mean_return", 10.5}};
    const std::vector<std::string> rows = lines_of(ppo::stats_csv_text({u}));
    ASSERT_EQ(rows.size(), 2u);
    std::vector<std::string> names, cells;
    std::istringstream header(rows[0]), row(rows[1]);
    for (std::string cell; std::getline(header, cell, ',');) names.push_back(cell);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    ASSERT_EQ(names.size(), expected.size());
    ASSERT_EQ(cells.size(), names.size());
    for (std::size_t i = 0; i < names.size(); ++i) {
        SCOPED_TRACE(names[i]);
        ASSERT_EQ(expected.count(names[i]), 1u) << "a column of no known field";
        EXPECT_EQ(std::strtod(cells[i].c_str(), nullptr), expected.at(names[i]));
    }
}

struct ConstantRate : TinyCartPole {
    static constexpr bool anneal_lr = false;
};

TEST(Training, LearningRateWithoutAnnealingStaysConstant) {
    const TrainedRun<ConstantRate> run = train<ConstantRate>(3, 3 * ppo_test::Agent<ConstantRate>::batch_size);
    ASSERT_EQ(run.result.update_log.size(), 3u);
    for (const ppo::UpdateRecord& record : run.result.update_log) EXPECT_EQ(record.learning_rate_actor, ConstantRate::learning_rate_actor);
}

// Early stopping asks for two standard errors of margin (std / sqrt(episodes)) above the threshold.
TEST(Training, PassingTheThresholdNeedsTwoStandardErrors) {
    const double threshold = 475.0;
    const int episodes = 25;                    // standard error = std / 5
    EXPECT_TRUE(ppo::passes_threshold({485.0, 24.0}, episodes, threshold));   // 485 - 2 * 4.8 = 475.4
    EXPECT_FALSE(ppo::passes_threshold({485.0, 26.0}, episodes, threshold));  // 485 - 2 * 5.2 = 474.6
    EXPECT_FALSE(ppo::passes_threshold({476.0, 5.0}, episodes, threshold));   // past it, by less than 2 SE
    EXPECT_TRUE(ppo::passes_threshold({475.0, 0.0}, episodes, threshold));    // exactly there, no spread
}

// In a real run, training stops at the first evaluation that passes with the margin, and not at
// an earlier one that was past the threshold without it (the seed is one where such a lucky
// evaluation comes first, so a rule without the margin would stop there and fail this).
TEST(Training, EarlyStopWaitsForTheMargin) {
    using A = ppo_test::Agent<TinyCartPole>;
    auto agent = std::make_unique<A>(kEarlyStopSeed);
    auto trainer = std::make_unique<ppo_test::Trainer<TinyCartPole>>(*agent, kEarlyStopSeed);
    ppo::TrainOptions options;
    options.seed = kEarlyStopSeed;
    options.total_steps = TinyCartPole::total_steps;
    options.early_stop = true;
    options.quiet = true;
    const ppo::TrainResult result = trainer->train(options);
    ASSERT_TRUE(result.stopped_early);
    ASSERT_FALSE(result.evaluations.empty());
    const int n = TinyCartPole::periodic_eval_episodes;
    const double threshold = ppo::CartPole::solved_return;
    int lucky = 0;  // evaluations past the threshold but not by the margin
    for (std::size_t k = 0; k < result.evaluations.size(); ++k) {
        const ppo::EvaluationPoint& e = result.evaluations[k];
        const bool passes = ppo::passes_threshold({e.mean_return, e.std_return}, n, threshold);
        EXPECT_EQ(passes, k + 1 == result.evaluations.size()) << "evaluation " << k << " mean " << e.mean_return;
        if (!passes && e.mean_return >= threshold) ++lucky;
    }
    EXPECT_GE(lucky, 1) << "pick a seed whose run has an evaluation past the threshold without the margin";
    EXPECT_EQ(result.evaluations.back().update, result.updates);
}

TEST(Training, DifferentSeedsDiffer) {
    const TrainedRun<TinyCartPole> a = train<TinyCartPole>(7, 3000);
    const TrainedRun<TinyCartPole> b = train<TinyCartPole>(8, 3000);
    const std::vector<double> pa = parameters(*a.agent), pb = parameters(*b.agent);
    int differing = 0;
    for (std::size_t i = 0; i < pa.size(); ++i) differing += pa[i] != pb[i];
    EXPECT_GT(differing, int(pa.size()) / 2);
    // The initializations differ as well, not only the runs.
    EXPECT_FALSE(bit_identical(parameters(ppo_test::Agent<TinyCartPole>(7)), parameters(ppo_test::Agent<TinyCartPole>(8))));
}

// ---- the rollout and the evaluations --------------------------------------------------------------

// A step that is both terminated and truncated (the pole falls on the time limit's last step) is
// a termination: no future to bootstrap (issue 20: only the verbatim quote of the rollout caught
// a mutant that kept it as truncated). CartPole with such steps forced every 7th step.
struct FallsOnTheLimit : ppo::CartPole {
    ppo::StepResult<4> step(const double* action) {
        ppo::StepResult<4> r = ppo::CartPole::step(action);
        if (elapsed_steps % 7 == 0) r.terminated = r.truncated = true;
        return r;
    }
};
struct FallsOnTheLimitConfig : ppo::Defaults {
    using Env = FallsOnTheLimit;
    using Policy = ppo::Categorical<2>;
    using Actor = ppo::Mlp<4, 2, ppo::Activation::Relu, 8>;
    using Critic = ppo::Mlp<4, 1, ppo::Activation::Relu, 8>;
    static constexpr int num_envs = 2, num_steps = 64;
};
TEST(Rollout, AStepBothTerminatedAndTruncatedIsATermination) {
    ppo_test::Agent<FallsOnTheLimitConfig> agent(3);
    ppo_test::Trainer<FallsOnTheLimitConfig> trainer(agent, 3);
    ppo::TrainOptions options;  // one rollout (and its update): the memory keeps the rollout
    options.seed = 3;
    options.total_steps = 2 * 64;
    options.early_stop = false;
    options.quiet = true;
    trainer.train(options);
    int both = 0, terminated = 0;
    for (int slot = 0; slot < 2 * 64; ++slot) {
        both += trainer.memory.terminated[slot] && trainer.memory.truncated[slot];
        terminated += trainer.memory.terminated[slot] != 0;
    }
    EXPECT_EQ(both, 0);
    EXPECT_GE(terminated, 2 * (64 / 7));  // at least the forced ones
}

// No two evaluations of a run share a start (issue 20: a mutant that gave every periodic evaluation
// the same starts passed every test): the periodic evaluations' episodes (20 each) after every
// update up to 20,000, and the final evaluation's 100, for seeds 0 to 20, are all different seeds.
TEST(Evaluations, NoTwoShareAStart) {
    for (std::uint64_t seed = 0; seed <= 20; ++seed) {
        std::vector<std::uint64_t> starts;
        for (long long update = 1; update <= 20000; ++update)
            for (int k = 0; k < 20; ++k) starts.push_back(ppo::periodic_evaluation_seed(seed, update) + std::uint64_t(k));
        for (int k = 0; k < 100; ++k) starts.push_back(ppo::final_evaluation_seed(seed) + std::uint64_t(k));
        std::sort(starts.begin(), starts.end());
        EXPECT_EQ(std::adjacent_find(starts.begin(), starts.end()), starts.end()) << "seed " << seed;
    }
}

// ---- Pendulum --------------------------------------------------------------------------------------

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
    std::unique_ptr<ppo_test::Agent<SmallPendulum>> agent;
    ppo::TrainResult result;
};

TrainedPendulum train_small(std::uint64_t seed) {
    TrainedPendulum out{std::make_unique<ppo_test::Agent<SmallPendulum>>(seed), {}};
    auto trainer = std::make_unique<ppo_test::Trainer<SmallPendulum>>(*out.agent, seed);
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
    using Model = ppo_test::Agent<SmallPendulum>::Model;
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
    ppo_test::Agent<SmallPendulum> loaded(12345);  // other initial parameters, empty statistics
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
    const auto before = std::make_unique<ppo_test::Agent<C>>(seed);  // the parameters the rollout used
    auto agent = std::make_unique<ppo_test::Agent<C>>(seed);
    auto trainer = std::make_unique<ppo_test::Trainer<C>>(*agent, seed);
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
