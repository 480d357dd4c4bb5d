// training_test.cpp: training end to end, checkpoints, and the ppo_cartpole command line.
//
// (a) A small CartPole configuration learns: after a short seeded run its deterministic policy
//     lasts clearly longer than random actions do, measured here on the same environment; runs are
//     reproducible bit for bit, and the seed matters.
// (b) Checkpoints round-trip exactly, and every kind of damage is refused with its own status,
//     leaving the agent as it was.
// (c) The ppo_cartpole program: flags, exit codes, its result line, --save/--load, --csv/--plot;
//     and that ppo_acrobot's defaults solve Acrobot-v1.
#include <gtest/gtest.h>

#include "ppo.hpp"

#include <sys/stat.h>  // mkfifo (POSIX), for the pipe case
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

std::vector<std::string> lines_of(const std::string& text);  // (with the command-line tests, below)
using ppo::Activation;

// The shape of CartPoleConfig in ppo_cartpole.cpp, small enough to learn in a fraction of a second.
struct TinyCartPole : ppo::Defaults {
    using Env = ppo::CartPole;
    using Actor = ppo::Mlp<4, 2, Activation::Tanh, 32>;
    using Critic = ppo::Mlp<4, 1, Activation::Tanh, 32>;
    using Policy = ppo::Categorical<2>;

    static constexpr long long total_steps = 40960;
    static constexpr int num_steps = 64;

    static constexpr double learning_rate_actor = 2.5e-3;
    static constexpr double learning_rate_critic = 2.5e-3;

    static constexpr bool orthogonal_init = false;
    static constexpr double actor_last_layer_scale = 1.0;
};

// The same with observation normalization, so that a checkpoint's statistics matter.
struct TinyNormalized : TinyCartPole {
    static constexpr bool normalize_observations = true;
};

// Other network sizes: its checkpoints must not load into TinyCartPole.
struct OtherSizes : TinyCartPole {
    using Actor = ppo::Mlp<4, 2, Activation::Tanh, 16, 16>;
    using Critic = ppo::Mlp<4, 1, Activation::Tanh, 16>;
    using Policy = ppo::Categorical<2>;
};

template <class Config>
struct TrainedRun {
    std::unique_ptr<ppo::Agent<Config>> agent;
    ppo::TrainResult result;
};

template <class Config>
TrainedRun<Config> train(std::uint64_t seed, long long steps) {
    TrainedRun<Config> run;
    run.agent = std::make_unique<ppo::Agent<Config>>(seed);
    auto trainer = std::make_unique<ppo::Trainer<Config>>(*run.agent, seed);
    ppo::TrainOptions options;
    options.seed = seed;
    options.total_steps = steps;
    options.early_stop = false;
    options.quiet = true;
    run.result = trainer->train(options);
    return run;
}

template <class Config>
std::vector<double> parameters(const ppo::Agent<Config>& agent) {
    using Model = typename ppo::Agent<Config>::Model;
    return std::vector<double>(agent.model.params(), agent.model.params() + Model::num_params);
}

bool bit_identical(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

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

// ---- (a) training ----------------------------------------------------------------------------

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
    ppo::Agent<TinyCartPole> untrained(seed);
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
    const ppo::Agent<TinyCartPole> initial(4);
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
    const ppo::Agent<Diverging> untrained(seed);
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
    const ppo::Agent<DivergingOnTheLastStep> untrained(seed);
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
    const ppo::Agent<DivergingOnTheLastStep> untrained(seed);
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
    const TrainedRun<TinyCartPole> run = train<TinyCartPole>(3, num_updates * ppo::Agent<TinyCartPole>::batch_size);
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
    const TrainedRun<TinyCartPole> run = train<TinyCartPole>(5, 6 * ppo::Agent<TinyCartPole>::batch_size);
    const std::vector<ppo::UpdateRecord>& log = run.result.update_log;
    ASSERT_EQ(log.size(), 6u);
    for (const ppo::UpdateRecord& u : log) {
        SCOPED_TRACE("update " + std::to_string(u.update));
        EXPECT_EQ(u.env_steps, u.update * ppo::Agent<TinyCartPole>::batch_size);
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

struct ConstantRate : TinyCartPole {
    static constexpr bool anneal_lr = false;
};

TEST(Training, LearningRateWithoutAnnealingStaysConstant) {
    const TrainedRun<ConstantRate> run = train<ConstantRate>(3, 3 * ppo::Agent<ConstantRate>::batch_size);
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
    using A = ppo::Agent<TinyCartPole>;
    auto agent = std::make_unique<A>(kEarlyStopSeed);
    auto trainer = std::make_unique<ppo::Trainer<TinyCartPole>>(*agent, kEarlyStopSeed);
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
    EXPECT_FALSE(bit_identical(parameters(ppo::Agent<TinyCartPole>(7)), parameters(ppo::Agent<TinyCartPole>(8))));
}

// ---- (b) checkpoints -----------------------------------------------------------------------------

// A fresh directory per test, removed afterwards.
class TempDir : public testing::Test {
protected:
    fs::path dir;
    void SetUp() override {
        const testing::TestInfo* info = testing::UnitTest::GetInstance()->current_test_info();
        std::string name = std::string(info->test_suite_name()) + "_" + info->name();
        for (char& c : name)
            if (c == '/') c = '_';
        dir = fs::path(testing::TempDir()) / ("ppo_training_test_" + std::to_string(getpid()) + "_" + name);
        fs::remove_all(dir);
        ASSERT_TRUE(fs::create_directories(dir)) << dir;
    }
    void TearDown() override {
        std::error_code ignored;
        fs::remove_all(dir, ignored);
    }
    std::string path(const std::string& file) const { return (dir / file).string(); }
};

std::vector<char> read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::vector<char>& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
}

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

using NormAgent = ppo::Agent<TinyNormalized>;

bool same_agent(const NormAgent& a, const NormAgent& b) {
    return bit_identical(parameters(a), parameters(b)) &&
           std::memcmp(a.obs_stats.mean.data(), b.obs_stats.mean.data(), sizeof a.obs_stats.mean) == 0 &&
           std::memcmp(a.obs_stats.var.data(), b.obs_stats.var.data(), sizeof a.obs_stats.var) == 0 &&
           std::memcmp(&a.obs_stats.count, &b.obs_stats.count, sizeof a.obs_stats.count) == 0;
}

class Checkpoint : public TempDir {
protected:
    std::unique_ptr<NormAgent> trained;
    std::string good;  // a valid checkpoint of `trained`
    std::vector<char> good_bytes;
    void SetUp() override {
        TempDir::SetUp();
        trained = std::move(train<TinyNormalized>(5, 2048).agent);
        good = path("agent.ckpt");
        ASSERT_EQ(ppo::save_agent(*trained, good), "");
        good_bytes = read_bytes(good);
        ASSERT_GT(good_bytes.size(), 16u);
    }
    // Loads `file` into an agent that is not `trained`, expects `status`, and expects the agent
    // untouched. Returns the message.
    std::string expect_refused(const std::string& file, ppo::LoadStatus status) {
        NormAgent agent(77);
        agent.obs_stats.mean.fill(0.25);  // not the defaults, to see that nothing is overwritten
        agent.obs_stats.count = 3;
        const NormAgent before = agent;
        const ppo::LoadResult r = ppo::load_agent(agent, file);
        EXPECT_EQ(int(r.status), int(status)) << r.message;
        EXPECT_TRUE(same_agent(agent, before)) << "a failed load changed the agent";
        EXPECT_NE(r.message.find(file), std::string::npos) << "the message names the file: " << r.message;
        return r.message;
    }
    std::string damaged(const std::string& name, const std::vector<char>& bytes) {
        const std::string p = path(name);
        write_bytes(p, bytes);
        return p;
    }
    static constexpr std::size_t header = 16;  // magic, version, count
    std::size_t payload_start() const {
        std::uint32_t count = 0;
        std::memcpy(&count, good_bytes.data() + 12, 4);
        return header + 4 * std::size_t(count);
    }
};

// A checkpoint whose checksum is right but whose numbers cannot be used: refused, by name.
TEST_F(Checkpoint, NonFiniteOrImpossibleNumbersAreRefused) {
    const std::size_t params_at = payload_start();
    constexpr int P = NormAgent::Model::num_params, D = NormAgent::Model::obs_dim;
    auto with = [&](std::size_t double_index, double value) {
        std::vector<char> bytes = good_bytes;
        std::memcpy(bytes.data() + params_at + 8 * double_index, &value, 8);
        const std::uint64_t sum = ppo::fnv1a(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size() - 8);
        std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);  // a valid checksum over the bad number
        return bytes;
    };
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    EXPECT_NE(expect_refused(damaged("nan.ckpt", with(3, nan)), ppo::LoadStatus::Corrupted).find("parameter 3 is not finite"), std::string::npos);
    EXPECT_NE(expect_refused(damaged("inf.ckpt", with(P - 1, -inf)), ppo::LoadStatus::Corrupted).find("not finite"), std::string::npos);
    EXPECT_NE(expect_refused(damaged("mean.ckpt", with(P, nan)), ppo::LoadStatus::Corrupted).find("observation mean 0"), std::string::npos);
    EXPECT_NE(expect_refused(damaged("var.ckpt", with(P + D + 1, -0.5)), ppo::LoadStatus::Corrupted).find("observation variance 1"), std::string::npos);
    EXPECT_NE(expect_refused(damaged("count.ckpt", with(P + 2 * D, 0.0)), ppo::LoadStatus::Corrupted).find("count"), std::string::npos);
    // A header that claims an empty shape record: refused as too short, with nothing read (the
    // fuzzer once found a memcpy from a null pointer here).
    std::vector<char> empty_shape(good_bytes.begin(), good_bytes.begin() + 16);
    const std::uint32_t zero = 0;
    std::memcpy(empty_shape.data() + 12, &zero, 4);
    expect_refused(damaged("empty_shape.ckpt", empty_shape), ppo::LoadStatus::Truncated);
}

// The temporary a save writes is created exclusively under a name of its own: a link planted at
// the old fixed name PATH.tmp is not followed, and nothing but the checkpoint is left behind.
TEST_F(Checkpoint, SaveFollowsNoLinkAndLeavesNothingBehind) {
    const std::string precious = path("precious.txt");
    write_bytes(precious, {'k', 'e', 'e', 'p'});
    const std::string target = path("x.ckpt");
    fs::create_symlink(precious, target + ".tmp");
    ASSERT_EQ(ppo::save_agent(*trained, target), "");
    EXPECT_EQ(read_bytes(precious), (std::vector<char>{'k', 'e', 'e', 'p'}));
    EXPECT_EQ(read_bytes(target), good_bytes);
    int stray = 0;
    for (const auto& entry : fs::directory_iterator(dir))
        stray += entry.path().filename().string().find(".tmp-") != std::string::npos;
    EXPECT_EQ(stray, 0);
    // A device, a folder or a link as the output itself is refused, and left as it was.
    EXPECT_NE(ppo::save_agent(*trained, "/dev/null").find("not a regular file"), std::string::npos);
    EXPECT_NE(ppo::save_agent(*trained, dir.string()).find("not a regular file"), std::string::npos);
    EXPECT_NE(ppo::save_agent(*trained, target + ".tmp").find("not a regular file"), std::string::npos);
    EXPECT_EQ(read_bytes(precious), (std::vector<char>{'k', 'e', 'e', 'p'}));
}

// A save replaces the file by a rename of a new one, never by writing into the old one: a second
// name (a hard link) of the old checkpoint keeps the old bytes. Writing straight to the path would
// change them, and a crash halfway would leave half a file.
TEST_F(Checkpoint, SaveReplacesTheFileRatherThanWritingIntoIt) {
    const std::string second_name = path("second_name.ckpt");
    fs::create_hard_link(good, second_name);
    const NormAgent other(41);
    ASSERT_EQ(ppo::save_agent(other, good), "");
    EXPECT_EQ(read_bytes(second_name), good_bytes) << "the old file was written into";
    EXPECT_NE(read_bytes(good), good_bytes);
}

// Only a regular file is read: a device could be endless, a pipe would block.
TEST_F(Checkpoint, DevicesAndPipesAreNotRead) {
    if (fs::exists("/dev/zero")) expect_refused("/dev/zero", ppo::LoadStatus::NotACheckpoint);
    const std::string fifo = path("fifo");
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    expect_refused(fifo, ppo::LoadStatus::NotACheckpoint);  // returns at once instead of blocking
}

TEST_F(Checkpoint, RoundTripIsExact) {
    ASSERT_GT(trained->obs_stats.count, 1.0);  // the statistics are not the defaults
    NormAgent loaded(123);  // another initialization
    ASSERT_FALSE(same_agent(loaded, *trained));
    const ppo::LoadResult r = ppo::load_agent(loaded, good);
    EXPECT_EQ(int(r.status), int(ppo::LoadStatus::Ok)) << r.message;
    EXPECT_EQ(r.message, "");
    EXPECT_TRUE(same_agent(loaded, *trained));
    // It plays exactly the same, normalization included.
    const ppo::EvalResult a = ppo::evaluate(*trained, 5, 2024);
    const ppo::EvalResult b = ppo::evaluate(loaded, 5, 2024);
    EXPECT_EQ(a.mean, b.mean);
    EXPECT_EQ(a.std, b.std);
    // Saving the loaded agent writes the same bytes.
    ASSERT_EQ(ppo::save_agent(loaded, path("again.ckpt")), "");
    EXPECT_EQ(read_bytes(path("again.ckpt")), good_bytes);
    // The layout is the documented one: magic, version 1, then the size accounts for the payload.
    EXPECT_EQ(std::memcmp(good_bytes.data(), "PPOCKPT\0", 8), 0);
    std::uint32_t version = 0;
    std::memcpy(&version, good_bytes.data() + 8, 4);
    EXPECT_EQ(version, ppo::checkpoint_version);
    EXPECT_EQ(good_bytes.size(), payload_start() + 8 * std::size_t(ppo::ModelOf<TinyNormalized>::num_params + 2 * 4 + 1) + 8);
}

TEST_F(Checkpoint, SaveLeavesNoTemporaryAndReplacesAnOldFile) {
    // Saving another agent over the file replaces it.
    const NormAgent other(31);
    ASSERT_EQ(ppo::save_agent(other, good), "");
    NormAgent loaded(32);
    ASSERT_EQ(int(ppo::load_agent(loaded, good).status), int(ppo::LoadStatus::Ok));
    EXPECT_TRUE(same_agent(loaded, other));
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir)) files.push_back(entry.path().filename());
    EXPECT_EQ(files.size(), 1u) << "only agent.ckpt should be there";
}

TEST_F(Checkpoint, SaveToAnUnwritablePlaceFails) {
    const std::string missing_dir = path("no_such_dir/agent.ckpt");
    const std::string error = ppo::save_agent(*trained, missing_dir);
    EXPECT_NE(error, "");
    EXPECT_NE(error.find("no_such_dir"), std::string::npos) << error;
    EXPECT_FALSE(fs::exists(path("no_such_dir")));
    // A directory that is really a file (this fails even for root, unlike a read-only directory).
    const std::string under_file = good + "/agent.ckpt";
    EXPECT_NE(ppo::save_agent(*trained, under_file), "");
    EXPECT_EQ(read_bytes(good), good_bytes);  // the file in the way is untouched
}

// A read-only folder stops everyone but root. As root (as in CI), the save runs in a child process
// that has given up root for the user "nobody" (uid and gid 65534), so the case is tested there too.
TEST_F(Checkpoint, SaveIntoAReadOnlyFolderFails) {
    const fs::path ro = dir / "read_only";
    fs::create_directory(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                            fs::perms::others_read | fs::perms::others_exec);
    const std::string target = (ro / "agent.ckpt").string();
    if (geteuid() != 0) {
        const std::string error = ppo::save_agent(*trained, target);
        EXPECT_NE(error.find("Permission denied"), std::string::npos) << error;
    } else {
        const pid_t child = fork();
        ASSERT_GE(child, 0);
        if (child == 0) {  // exit codes: 0 refused with the system's reason, 1 saved, 2 could not drop root
            if (setgid(65534) != 0 || setuid(65534) != 0 || geteuid() == 0) _exit(2);
            const std::string error = ppo::save_agent(*trained, target);
            _exit(error.find("Permission denied") != std::string::npos ? 0 : 1);
        }
        int status = 0;
        ASSERT_EQ(waitpid(child, &status, 0), child);
        ASSERT_TRUE(WIFEXITED(status));
        EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the save did not fail with 'Permission denied'; 2: could not become nobody";
    }
    EXPECT_TRUE(fs::is_empty(ro)) << "nothing may be left in the folder";
    fs::permissions(ro, fs::perms::owner_all);
}

TEST_F(Checkpoint, MissingFile) {
    const std::string m = expect_refused(path("does_not_exist.ckpt"), ppo::LoadStatus::Missing);
    EXPECT_NE(m.find("cannot open"), std::string::npos) << m;
}

TEST_F(Checkpoint, TruncatedFile) {
    const std::size_t n = good_bytes.size();
    for (std::size_t cut : {std::size_t(0), std::size_t(5), std::size_t(12), payload_start() - 2, payload_start() + 3, n / 2, n - 8, n - 1}) {
        SCOPED_TRACE("cut to " + std::to_string(cut) + " of " + std::to_string(n) + " bytes");
        const std::vector<char> bytes(good_bytes.begin(), good_bytes.begin() + std::ptrdiff_t(cut));
        const std::string m = expect_refused(damaged("cut.ckpt", bytes), ppo::LoadStatus::Truncated);
        EXPECT_NE(m.find("truncated"), std::string::npos) << m;
    }
}

TEST_F(Checkpoint, FlippedByteIsCorrupted) {
    const std::size_t start = payload_start(), n = good_bytes.size();
    std::vector<std::size_t> offsets{start, start + 1, n - 9, n - 1, n - 8};  // first and last payload bytes, the checksum
    for (std::size_t at = start + 7; at < n - 8; at += 97) offsets.push_back(at);
    for (std::size_t at : offsets) {
        SCOPED_TRACE("byte " + std::to_string(at));
        std::vector<char> bytes = good_bytes;
        bytes[at] = char(bytes[at] ^ 0x10);
        const std::string m = expect_refused(damaged("flipped.ckpt", bytes), ppo::LoadStatus::Corrupted);
        EXPECT_NE(m.find("checksum"), std::string::npos) << m;
    }
}

TEST_F(Checkpoint, TrailingBytesAreCorrupted) {
    std::vector<char> bytes = good_bytes;
    bytes.push_back('x');
    const std::string m = expect_refused(damaged("long.ckpt", bytes), ppo::LoadStatus::Corrupted);
    EXPECT_NE(m.find("too many"), std::string::npos) << m;
}

TEST_F(Checkpoint, TextFileIsNotACheckpoint) {
    const std::string text = path("notes.txt");
    std::ofstream(text) << "These are not the weights you are looking for.\n";
    const std::string m = expect_refused(text, ppo::LoadStatus::NotACheckpoint);
    EXPECT_NE(m.find("not a PPO checkpoint"), std::string::npos) << m;
}

TEST_F(Checkpoint, OtherVersion) {
    // Bytes 8..11 hold the version; the version is checked before the checksum, so the stale
    // checksum does not hide it.
    std::vector<char> bytes = good_bytes;
    const std::uint32_t version = ppo::checkpoint_version + 1;
    std::memcpy(bytes.data() + 8, &version, 4);
    const std::string m = expect_refused(damaged("v2.ckpt", bytes), ppo::LoadStatus::WrongVersion);
    EXPECT_NE(m.find("version " + std::to_string(version)), std::string::npos) << m;
}

TEST_F(Checkpoint, OtherNetworkSizes) {
    const ppo::Agent<OtherSizes> other(3);
    const std::string file = path("other.ckpt");
    ASSERT_EQ(ppo::save_agent(other, file), "");
    const std::string m = expect_refused(file, ppo::LoadStatus::OtherSizes);
    EXPECT_NE(m.find("other sizes"), std::string::npos) << m;
    // And the other way round: this configuration's file does not load into the other.
    ppo::Agent<OtherSizes> into(4);
    EXPECT_EQ(int(ppo::load_agent(into, good).status), int(ppo::LoadStatus::OtherSizes));
    // The same sizes with observation normalization switched off: the file is compatible.
    ppo::Agent<TinyCartPole> plain(6);
    EXPECT_EQ(int(ppo::load_agent(plain, good).status), int(ppo::LoadStatus::Ok));
    EXPECT_TRUE(bit_identical(parameters(plain), parameters(*trained)));
}

TEST_F(Checkpoint, EveryFailureHasItsOwnMessage) {
    std::vector<char> flipped = good_bytes;
    flipped[payload_start() + 20] ^= 1;
    std::vector<char> v9 = good_bytes;
    v9[8] = 9;
    const std::string text = path("t.txt");
    std::ofstream(text) << "plain text, long enough to hold a header\n";
    const ppo::Agent<OtherSizes> other(3);
    ASSERT_EQ(ppo::save_agent(other, path("o.ckpt")), "");
    const std::vector<std::string> messages{
        expect_refused(path("nope.ckpt"), ppo::LoadStatus::Missing),
        expect_refused(damaged("c.ckpt", std::vector<char>(good_bytes.begin(), good_bytes.begin() + 40)), ppo::LoadStatus::Truncated),
        expect_refused(damaged("f.ckpt", flipped), ppo::LoadStatus::Corrupted),
        expect_refused(text, ppo::LoadStatus::NotACheckpoint),
        expect_refused(damaged("v.ckpt", v9), ppo::LoadStatus::WrongVersion),
        expect_refused(path("o.ckpt"), ppo::LoadStatus::OtherSizes),
    };
    for (std::size_t i = 0; i < messages.size(); ++i)
        for (std::size_t j = i + 1; j < messages.size(); ++j) EXPECT_NE(messages[i], messages[j]);
}

// ---- (c) the command line --------------------------------------------------------------------------

std::string quoted(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

struct Outcome {
    int status = -1;  // the exit code
    std::string out, err;
};

class Cli : public TempDir {
protected:
    int runs = 0;
    const char* program = PPO_CARTPOLE_BIN;  // the program run() runs
    // Runs the program with `args`; stdout and stderr go to files (or both to one, `merged`).
    Outcome run(const std::string& args, bool merged = false) {
        const std::string n = std::to_string(runs++);
        const std::string out = path("stdout" + n), err = path("stderr" + n);
        const std::string command = quoted(program) + " " + args + " > " + quoted(out) +
                                    (merged ? " 2>&1" : " 2> " + quoted(err)) + " < /dev/null";
        const int raw = std::system(command.c_str());
        Outcome o;
        EXPECT_TRUE(WIFEXITED(raw)) << command;
        o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
        o.out = read_text(out);
        o.err = merged ? o.out : read_text(err);
        return o;
    }
};

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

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
    ppo::Agent<FallsOnTheLimitConfig> agent(3);
    ppo::Trainer<FallsOnTheLimitConfig> trainer(agent, 3);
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

// "result k1=v1 k2=v2 ..." -> the keys in order, and their values.
std::vector<std::pair<std::string, std::string>> tokens_of(const std::string& line) {
    std::vector<std::pair<std::string, std::string>> kv;
    std::istringstream in(line);
    std::string word;
    in >> word;  // "result"
    while (in >> word) {
        const std::size_t eq = word.find('=');
        kv.emplace_back(word.substr(0, eq), eq == std::string::npos ? "" : word.substr(eq + 1));
    }
    return kv;
}

bool is_timing(const std::string& key) { return key == "train_seconds" || key.find("_us_") != std::string::npos; }

TEST_F(Cli, BadFlagsExitWithStatus2AndSayWhichFlag) {
    const std::vector<std::pair<std::string, std::string>> cases{
        {"--bogus", "--bogus"},
        {"--seed", "--seed"},
        {"--seed abc", "--seed"},
        {"--steps -5", "--steps"},
        {"--eval-episodes 0", "--eval-episodes"},
        {"--steps 12x", "--steps"},
        {"--quiet --load", "--load"},
        // An empty name is refused, not taken for "not given" (--load "$UNSET" must not train).
        {"--load ''", "--load needs a file name"},
        {"--save ''", "--save needs a file name"},
        {"--csv ''", "--csv needs a file name"},
        {"--plot ''", "--plot needs a file name"},
        {"--replay ''", "--replay needs a file name"},
        {"--live-replay ''", "--live-replay needs a file name"},
        {"--replay x.svg --live-replay x.svg", "--replay and --live-replay name the same file"},
        {"--load x.ckpt --live-replay y.svg", "--live-replay does nothing with --load"},
        // Two outputs naming one file would destroy it; so would a file and another's temporary.
        {"--save x.out --csv x.out", "--save and --csv name the same file"},
        {"--save x.out --plot x.out", "--save and --plot name the same file"},
        {"--csv x.out --plot x.out", "--csv and --plot name the same file"},
        {"--plot x.out --replay x.out", "--plot and --replay name the same file"},
        {"--load x.out --replay x.out", "--load and --replay name the same file"},
        {"--load x.out --save y.out --plot x.out", "--plot does nothing with --load"},
        // Flags that would do nothing with --load are refused, not ignored.
        {"--load a.ckpt --steps 100", "--steps does nothing with --load"},
        {"--load a.ckpt --no-early-stop", "--no-early-stop does nothing with --load"},
        {"--load a.ckpt --csv c.csv", "--csv does nothing with --load"},
        {"--load a.ckpt --stats s.csv", "--stats does nothing with --load"},
        {"--csv x.out --stats x.out", "--csv and --stats name the same file"},
        // An output that is not a regular file, or in no folder, is refused before training.
        {"--csv /dev/null", "--csv: /dev/null exists and is not a regular file"},
        {"--replay /dev/null", "--replay: /dev/null exists and is not a regular file"},
        {"--save /nonexistent_folder/x.ckpt", "--save: the folder /nonexistent_folder does not exist"},
        // A repeated flag is refused (which value was meant?), and so are flags that contradict.
        {"--seed 1 --seed 2", "--seed is given twice"},
        {"--quiet --quiet", "--quiet is given twice"},
        {"--render --quiet", "--render draws the episode, --quiet prints only the result line"},
    };
    for (const auto& [args, flag] : cases) {
        SCOPED_TRACE(args);
        const Outcome o = run(args, true);
        EXPECT_EQ(o.status, 2) << o.out;
        EXPECT_NE(o.out.find(flag), std::string::npos) << o.out;
        EXPECT_NE(o.out.find("usage:"), std::string::npos) << o.out;
        EXPECT_EQ(o.out.find("result env="), std::string::npos) << "it must not have run: " << o.out;
    }
    // The message goes to stderr, not stdout.
    const Outcome split = run("--bogus");
    EXPECT_EQ(split.status, 2);
    EXPECT_EQ(split.out, "");
    EXPECT_NE(split.err.find("--bogus"), std::string::npos) << split.err;
}

TEST_F(Cli, HelpExitsZeroAndPrintsUsage) {
    const Outcome o = run("--help");
    EXPECT_EQ(o.status, 0);
    EXPECT_EQ(o.out.rfind("usage:", 0), 0u) << o.out;
    // The budget is the configuration's number, the preset's with --preset (it said "the program's").
    EXPECT_NE(o.out.find("(default 500000, rounded up\n                      to whole rollouts of 512 steps)"), std::string::npos) << o.out;
    const Outcome preset = run("--preset cleanrl --help");
    EXPECT_EQ(preset.status, 0);
    EXPECT_NE(preset.out.find("(default 499712, rounded up"), std::string::npos) << preset.out;
    for (const char* flag : {"--seed", "--steps", "--eval-episodes", "--save", "--load", "--csv", "--plot", "--replay", "--live-replay", "--no-early-stop", "--quiet"})
        EXPECT_NE(o.out.find(flag), std::string::npos) << flag;
    EXPECT_EQ(o.err, "");
}

TEST_F(Cli, LoadingAMissingFileExits1) {
    const std::string missing = path("nonexistent.ckpt");
    const Outcome o = run("--quiet --load " + quoted(missing));
    EXPECT_EQ(o.status, 1);
    EXPECT_NE(o.err.find("error"), std::string::npos) << o.err;
    EXPECT_NE(o.err.find(missing), std::string::npos) << o.err;
    EXPECT_EQ(o.out.find("result env="), std::string::npos) << o.out;
    if (!fs::exists("/nonexistent")) {  // the conventional path that never exists
        const Outcome root = run("--load /nonexistent");
        EXPECT_EQ(root.status, 1);
        EXPECT_NE(root.err.find("/nonexistent"), std::string::npos) << root.err;
        EXPECT_NE(root.err.find("cannot open"), std::string::npos) << root.err;
    }
}

// Standard output that cannot be written (a full disk) is a failure, not a silent success.
TEST_F(Cli, AFailedWriteOfTheResultExits1) {
    if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full here";
    const std::string err = path("stderr_full");
    const int raw = std::system((quoted(PPO_CARTPOLE_BIN) + " --steps 512 --eval-episodes 1 --quiet > /dev/full 2> " + quoted(err)).c_str());
    ASSERT_TRUE(WIFEXITED(raw));
    EXPECT_EQ(WEXITSTATUS(raw), 1);
    EXPECT_NE(read_text(err).find("writing the output failed"), std::string::npos) << read_text(err);
}

// Two different names of one existing file (a hard link, a symbolic link) are one file too.
TEST_F(Cli, TwoNamesOfOneFileAreRefused) {
    const std::string original = path("curve.csv"), hard = path("hard.csv"), soft = path("soft.csv");
    write_bytes(original, {'x'});
    fs::create_hard_link(original, hard);
    fs::create_symlink(original, soft);
    const Outcome by_hard_link = run("--csv " + quoted(original) + " --plot " + quoted(hard), true);
    EXPECT_EQ(by_hard_link.status, 2);
    EXPECT_NE(by_hard_link.out.find("--csv and --plot name the same file"), std::string::npos) << by_hard_link.out;
    const Outcome by_symlink = run("--save " + quoted(soft) + " --csv " + quoted(original), true);
    EXPECT_EQ(by_symlink.status, 2);
    EXPECT_NE(by_symlink.out.find("--save and --csv name the same file"), std::string::npos) << by_symlink.out;
    EXPECT_EQ(read_bytes(original), std::vector<char>{'x'});  // untouched
}

// Two spellings of one file that does not exist yet are one file too (issue 20: --save ck.bin
// --csv ./ck.bin wrote the CSV over the agent): ./, a folder's .., absolute against relative, a
// folder reached through a link.
TEST_F(Cli, TwoSpellingsOfOneNewFileAreRefused) {
    fs::create_directories(path("dir/sub"));
    fs::create_directory_symlink(path("dir"), path("link"));
    const std::string relative = fs::relative(path("dir/ck.bin")).string();
    const std::vector<std::pair<std::string, std::string>> cases{
        {"--save " + quoted(path("dir/ck.bin")) + " --csv " + quoted(path("dir/./ck.bin")), "--save and --csv"},
        {"--save " + quoted(path("dir/ck.bin")) + " --plot " + quoted(path("dir/sub/../ck.bin")), "--save and --plot"},
        {"--save " + quoted(relative) + " --stats " + quoted(path("dir/ck.bin")), "--save and --stats"},
        {"--csv " + quoted(path("link/ck.bin")) + " --replay " + quoted(path("dir/ck.bin")), "--csv and --replay"},
        {"--dashboard " + quoted(path("dir//ck.bin")) + " --live-replay " + quoted(path("dir/ck.bin")), "--dashboard and --live-replay"},
    };
    for (const auto& [args, flags] : cases) {
        SCOPED_TRACE(args);
        const Outcome o = run(args, true);
        EXPECT_EQ(o.status, 2) << o.out;
        EXPECT_NE(o.out.find(flags + " name the same file"), std::string::npos) << o.out;
        EXPECT_FALSE(fs::exists(path("dir/ck.bin")));
    }
}

// An output's name of 235 to 255 bytes is legal; its temporary, 21 characters longer, is not, and
// the save failed with "File name too long" (issue 20). Its temporary now keeps what fits.
TEST_F(Cli, ALongestLegalNameIsWritten) {
    for (std::size_t length : {235u, 250u, 255u}) {
        const std::string name = path(std::string(length - 4, 'n') + ".bin"), csv = path(std::string(length - 4, 'c') + ".csv");
        const Outcome o = run("--steps 512 --eval-episodes 1 --quiet --save " + quoted(name) + " --csv " + quoted(csv));
        EXPECT_EQ(o.status, 0) << length << ": " << o.err;
        EXPECT_TRUE(fs::exists(name)) << length;
        EXPECT_TRUE(fs::exists(csv)) << length;
        for (const auto& entry : fs::directory_iterator(dir))
            EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << "left behind: " << entry.path();
        fs::remove(name);
        fs::remove(csv);
    }
}

// A file replaced keeps its mode: a 0600 checkpoint stayed private only until the next save made
// it 0644 (issue 20).
TEST_F(Cli, AReplacedFileKeepsItsMode) {
    const std::string name = path("private.bin");
    write_bytes(name, {'x'});
    fs::permissions(name, fs::perms::owner_read | fs::perms::owner_write);
    const Outcome o = run("--steps 512 --eval-episodes 1 --quiet --save " + quoted(name));
    ASSERT_EQ(o.status, 0) << o.err;
    EXPECT_GT(fs::file_size(name), 1u);
    EXPECT_EQ(fs::status(name).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
}

// --render into a file (not a terminal): the frames one after another, without escape codes.
TEST_F(Cli, RenderIntoAFileWritesPlainFrames) {
    const Outcome o = run("--steps 512 --eval-episodes 1 --render --no-early-stop");
    ASSERT_EQ(o.status, 0) << o.err;
    EXPECT_EQ(o.out.find("\033["), std::string::npos) << "escape codes in a file";
    EXPECT_NE(o.out.find("step   1 "), std::string::npos);
    EXPECT_NE(o.out.find("step   2 "), std::string::npos);
}

TEST_F(Cli, LoadAndSaveTheSameFileIsRefused) {
    const Outcome o = run("--load " + quoted(path("a.ckpt")) + " --save " + quoted(path("a.ckpt")), true);
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.out.find("same file"), std::string::npos) << o.out;
}

const char* const kShortRun = "--steps 2048 --no-early-stop --quiet --eval-episodes 3 --seed 3";

TEST_F(Cli, ShortRunPrintsOneReproducibleResultLine) {
    const Outcome first = run(kShortRun);
    ASSERT_EQ(first.status, 0) << first.err;
    EXPECT_EQ(first.err, "");
    const std::vector<std::string> lines = lines_of(first.out);
    ASSERT_EQ(lines.size(), 1u) << first.out;
    const std::string& line = lines[0];
    EXPECT_EQ(line.rfind("result env=CartPole-v1 seed=3 ", 0), 0u) << line;

    std::map<std::string, std::string> kv;
    for (const auto& [k, v] : tokens_of(line)) kv[k] = v;
    for (const char* key : {"env", "seed", "env_steps", "updates", "train_seconds", "solved", "eval_episodes", "eval_mean", "eval_std"})
        EXPECT_EQ(kv.count(key), 1u) << "missing " << key << " in " << line;
    EXPECT_EQ(kv["eval_episodes"], "3");
    const long long env_steps = std::atoll(kv["env_steps"].c_str());
    const int updates = std::atoi(kv["updates"].c_str());
    // --no-early-stop: the whole budget, rounded up to whole rollouts of env_steps / updates steps.
    EXPECT_GE(updates, 1);
    EXPECT_EQ(env_steps % updates, 0);
    EXPECT_GE(env_steps, 2048);
    EXPECT_LT(env_steps - 2048, env_steps / updates);
    const double mean = std::atof(kv["eval_mean"].c_str());
    EXPECT_GE(mean, 1.0);
    EXPECT_LE(mean, 500.0);
    EXPECT_GE(std::atof(kv["eval_std"].c_str()), 0.0);
    EXPECT_TRUE(kv["solved"] == "0" || kv["solved"] == "1") << kv["solved"];
    EXPECT_EQ(kv["solved"] == "1", mean >= 475.0);

    // Again: the same line, but for the timings.
    const Outcome second = run(kShortRun);
    ASSERT_EQ(second.status, 0) << second.err;
    const std::vector<std::string> again = lines_of(second.out);
    ASSERT_EQ(again.size(), 1u) << second.out;
    auto without_timings = [](const std::string& l) {
        std::vector<std::pair<std::string, std::string>> kept;
        for (const auto& t : tokens_of(l))
            if (!is_timing(t.first)) kept.push_back(t);
        return kept;
    };
    EXPECT_EQ(without_timings(line), without_timings(again[0])) << line << "\n" << again[0];
    EXPECT_GE(without_timings(line).size(), 8u);  // env, seed, env_steps, updates, solved, eval_*
}

// What `make run` does: the program with its default constants and seed solves CartPole-v1,
// stopping early, well within its budget.
TEST_F(Cli, TheDefaultsSolveCartPole) {
    const Outcome o = run("--quiet");
    ASSERT_EQ(o.status, 0) << o.err;
    std::map<std::string, std::string> kv;
    for (const auto& [k, v] : tokens_of(o.out)) kv[k] = v;
    EXPECT_EQ(kv["solved"], "1") << o.out;
    EXPECT_GE(std::atof(kv["eval_mean"].c_str()), 475.0) << o.out;
    EXPECT_EQ(kv["eval_episodes"], "100");
    EXPECT_LT(std::atoll(kv["env_steps"].c_str()), 500000) << "it should stop early, not use the whole budget";
}

#ifdef PPO_ACROBOT_BIN
// What `make run-acrobot` does: ppo_acrobot with its defaults and seed 1 solves Acrobot-v1 (the
// final 100-episode evaluation's mean return at least -100), stopping early. About a second.
TEST_F(Cli, TheDefaultsSolveAcrobot) {
    program = PPO_ACROBOT_BIN;
    const Outcome o = run("--seed 1 --quiet");
    ASSERT_EQ(o.status, 0) << o.err;
    std::map<std::string, std::string> kv;
    for (const auto& [k, v] : tokens_of(o.out)) kv[k] = v;
    EXPECT_EQ(kv["env"], "Acrobot-v1") << o.out;
    EXPECT_EQ(kv["solved"], "1") << o.out;
    EXPECT_GE(std::atof(kv["eval_mean"].c_str()), -100.0) << o.out;
    EXPECT_EQ(kv["eval_episodes"], "100");
    EXPECT_LT(std::atoll(kv["env_steps"].c_str()), 500000) << "it should stop early, not use the whole budget";
}

// A program without presets says so (it said "unknown flag '--preset'").
TEST_F(Cli, APresetOnAProgramWithoutPresetsIsNamed) {
    program = PPO_ACROBOT_BIN;
    const Outcome o = run("--preset cleanrl");
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.err.find("--preset: this program has no presets"), std::string::npos) << o.err;
}
#endif

TEST_F(Cli, SaveThenLoadGivesTheSameEvaluation) {
    const std::string ckpt = path("agent.ckpt");
    const Outcome saved = run(std::string(kShortRun) + " --save " + quoted(ckpt));
    ASSERT_EQ(saved.status, 0) << saved.err;
    ASSERT_TRUE(fs::exists(ckpt));
    for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    const Outcome loaded = run("--quiet --eval-episodes 3 --seed 3 --load " + quoted(ckpt));
    ASSERT_EQ(loaded.status, 0) << loaded.err;
    std::map<std::string, std::string> a, b;
    for (const auto& [k, v] : tokens_of(lines_of(saved.out).at(0))) a[k] = v;
    for (const auto& [k, v] : tokens_of(lines_of(loaded.out).at(0))) b[k] = v;
    ASSERT_EQ(a.count("eval_mean"), 1u);
    EXPECT_EQ(a["eval_mean"], b["eval_mean"]);
    EXPECT_EQ(a["eval_std"], b["eval_std"]);
    EXPECT_EQ(b["env_steps"], "0");  // nothing was trained
    EXPECT_EQ(b["updates"], "0");
    // The program's checkpoint is refused by a configuration of other sizes, as in (b).
    ppo::Agent<TinyCartPole> tiny(1);
    EXPECT_EQ(int(ppo::load_agent(tiny, ckpt).status), int(ppo::LoadStatus::OtherSizes));
    // A damaged checkpoint makes the program exit 1 and say why.
    std::vector<char> bytes = read_bytes(ckpt);
    bytes[bytes.size() / 2] ^= 0x40;
    write_bytes(ckpt, bytes);
    const Outcome damaged = run("--quiet --eval-episodes 3 --seed 3 --load " + quoted(ckpt));
    EXPECT_EQ(damaged.status, 1);
    EXPECT_NE(damaged.err.find("checksum"), std::string::npos) << damaged.err;
}

TEST_F(Cli, CsvAndPlot) {
    const std::string csv = path("curve.csv"), svg = path("curve.svg");
    const Outcome o = run(std::string(kShortRun) + " --csv " + quoted(csv) + " --plot " + quoted(svg));
    ASSERT_EQ(o.status, 0) << o.err;
    const std::vector<std::string> rows = lines_of(read_text(csv));
    ASSERT_GE(rows.size(), 2u);
    EXPECT_EQ(rows[0], "env_steps,episode,return");
    long long previous_steps = 0;
    for (std::size_t i = 1; i < rows.size(); ++i) {
        long long steps = 0;
        int episode = 0;
        double ret = 0;
        char tail = 0;
        ASSERT_EQ(std::sscanf(rows[i].c_str(), "%lld,%d,%lf%c", &steps, &episode, &ret, &tail), 3) << rows[i];
        EXPECT_EQ(episode, int(i));
        EXPECT_GE(steps, previous_steps);
        EXPECT_GE(ret, 1.0);
        EXPECT_LE(ret, 500.0);
        previous_steps = steps;
    }
    const std::string plot = read_text(svg);
    EXPECT_EQ(plot.rfind("<svg", 0), 0u) << plot.substr(0, 80);
    EXPECT_NE(plot.find("</svg>"), std::string::npos);
    EXPECT_NE(plot.find("<polyline"), std::string::npos);
    EXPECT_NE(plot.find("CartPole-v1"), std::string::npos);
    // --stats and --dashboard: one row per update, and one panel per statistic beside the returns.
    const std::string stats = path("stats.csv"), dashboard = path("dashboard.svg");
    const Outcome with_stats = run(std::string(kShortRun) + " --stats " + quoted(stats) + " --dashboard " + quoted(dashboard));
    ASSERT_EQ(with_stats.status, 0) << with_stats.err;
    EXPECT_EQ(lines_of(read_text(stats)).size(), 1u + 2048 / 512);  // the header, then 4 updates
    const std::string panels = read_text(dashboard);
    EXPECT_EQ(panels.rfind("<svg", 0), 0u);
    EXPECT_NE(panels.find("</svg>"), std::string::npos);
    std::size_t count = 0;
    for (std::size_t at = panels.find("<rect x="); at != std::string::npos; at = panels.find("<rect x=", at + 1)) ++count;
    EXPECT_EQ(count, 11u) << "the return curve and 10 statistics (approx_kl and old_approx_kl apart; no policy std: categorical)";
    for (const char* name : {"pg_loss", "v_loss", "entropy", "approx_kl", "clipfrac", "explained_variance", "grad_norm", "learning rate"})
        EXPECT_NE(panels.find(name), std::string::npos) << name;
    // An output in a missing folder is refused before training (exit 2), not found out after it.
    const Outcome bad = run(std::string(kShortRun) + " --csv " + quoted(path("missing/curve.csv")));
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("missing does not exist"), std::string::npos) << bad.err;
    EXPECT_EQ(bad.out.find("result env="), std::string::npos) << "it must not have trained: " << bad.out;
}

// --replay writes the final evaluation's first episode (tests/replay_test.cpp checks its frames);
// a saved agent, loaded with the same seed, plays the same episode, so the file is the same.
TEST_F(Cli, ReplayWritesTheFirstEvaluationEpisodeAlsoWithLoad) {
    const std::string ckpt = path("agent.ckpt"), trained = path("trained.svg"), loaded = path("loaded.svg");
    const Outcome o = run(std::string(kShortRun) + " --save " + quoted(ckpt) + " --replay " + quoted(trained));
    ASSERT_EQ(o.status, 0) << o.err;
    const std::string svg = read_text(trained);
    EXPECT_EQ(svg.rfind("<svg", 0), 0u) << svg.substr(0, 80);
    EXPECT_NE(svg.find("<animateTransform"), std::string::npos);
    EXPECT_NE(svg.find("CartPole-v1, seed 3"), std::string::npos);
    for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    const Outcome again = run("--quiet --eval-episodes 3 --seed 3 --load " + quoted(ckpt) + " --replay " + quoted(loaded));
    ASSERT_EQ(again.status, 0) << again.err;
    EXPECT_EQ(read_text(loaded), svg) << "the loaded agent replays the same episode";
    // An unusable --replay is refused before training (exit 2), not found out after it.
    const Outcome bad = run(std::string(kShortRun) + " --replay " + quoted(path("missing/replay.svg")));
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("--replay: the folder"), std::string::npos) << bad.err;
    EXPECT_NE(bad.err.find("missing does not exist"), std::string::npos) << bad.err;
    EXPECT_EQ(bad.out.find("result env="), std::string::npos) << "it must not have trained: " << bad.out;
    EXPECT_FALSE(fs::exists(path("missing")));
}

}  // namespace
