// tests/test_helpers.hpp: what several of the GoogleTest files share, so that each file holds only
// the tests of its own section of ppo.hpp: the gradient check of a graph against central
// differences (autograd, networks, policies, losses), small configurations that train in a
// fraction of a second and a way to train them (training, checkpoints, the command line,
// normalization, policies), and a fresh folder per test with its files read and written whole.
//
// tests/gradcheck.hpp and tests/markdown.hpp stay apart: examples/gradcheck.cpp and
// tests/check_numbers.cpp include them too, and they are programs without GoogleTest.
#ifndef PPO_TESTS_TEST_HELPERS_HPP
#define PPO_TESTS_TEST_HELPERS_HPP

#include <gtest/gtest.h>

#include "ppo.hpp"
#include "tools/ppo_tools.hpp"
#include "config_agent.hpp"
#include "gradcheck.hpp"

#include <unistd.h>  // getpid (POSIX): a folder name of this process's own

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace helpers {

// ---- gradients against central differences ----------------------------------------------------

inline constexpr double kStep = gradcheck::step;          // the finite-difference step
inline constexpr double kGradTol = gradcheck::tolerance;  // relative + absolute tolerance on a gradient
inline constexpr double kValueTol = 1e-12;                // tape value vs plain value
inline constexpr double kMargin = gradcheck::kink_margin; // how far every evaluation point stays from a kink

inline bool near_rel(double a, double b, double tol) { return std::abs(a - b) <= tol * (1.0 + std::abs(b)); }

using gradcheck::Build;
using gradcheck::central_differences;

// Builds `build` over leaves with values `x`, checks the root's value against `plain(x)` and the
// backpropagated gradient of every leaf against finite differences. Returns the gradients.
inline std::vector<double> check_gradients(const std::string& what, const std::vector<double>& x, const Build& build,
                                           const std::function<double(const std::vector<double>&)>& plain,
                                           int capacity = 512) {
    ppo::Tape t(capacity);
    std::vector<ppo::Var> leaves;
    for (double v : x) leaves.push_back(t.constant(v));
    t.set_mark();
    const ppo::Var root = build(t, leaves);
    const double expected = plain(x);
    EXPECT_TRUE(near_rel(root.value(), expected, kValueTol)) << what << ": tape value " << root.value()
                                                              << " vs plain " << expected;
    t.backward(root);
    std::vector<double> analytic;
    for (const ppo::Var& leaf : leaves) analytic.push_back(leaf.grad());
    const std::vector<double> fd = central_differences(t, leaves, build);
    for (std::size_t i = 0; i < x.size(); ++i)
        EXPECT_TRUE(near_rel(analytic[i], fd[i], kGradTol))
            << what << ": d/dx" << i << " backward " << analytic[i] << " vs finite difference " << fd[i];
    return analytic;
}

inline std::string point_text(const std::vector<double>& x) {
    std::string s = "at (";
    for (std::size_t i = 0; i < x.size(); ++i) s += (i ? ", " : "") + std::to_string(x[i]);
    return s + ")";
}

// ---- small configurations, and training them --------------------------------------------------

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

template <class Config>
struct TrainedRun {
    std::unique_ptr<ppo_test::Agent<Config>> agent;
    ppo::TrainResult result;
};

template <class Config>
TrainedRun<Config> train(std::uint64_t seed, long long steps) {
    TrainedRun<Config> run;
    run.agent = std::make_unique<ppo_test::Agent<Config>>(seed);
    auto trainer = std::make_unique<ppo_test::Trainer<Config>>(*run.agent, seed);
    ppo::TrainOptions options;
    options.seed = seed;
    options.total_steps = steps;
    options.early_stop = false;
    options.quiet = true;
    run.result = trainer->train(options);
    return run;
}

template <class Config>
std::vector<double> parameters(const ppo_test::Agent<Config>& agent) {
    using Model = typename ppo_test::Agent<Config>::Model;
    return std::vector<double>(agent.model.params(), agent.model.params() + Model::num_params);
}

inline bool bit_identical(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// ---- files ---------------------------------------------------------------------------------------

// A fresh directory per test, removed afterwards.
class TempDir : public testing::Test {
protected:
    std::filesystem::path dir;
    void SetUp() override {
        const testing::TestInfo* info = testing::UnitTest::GetInstance()->current_test_info();
        std::string name = std::string(info->test_suite_name()) + "_" + info->name();
        for (char& c : name)
            if (c == '/') c = '_';
        dir = std::filesystem::path(testing::TempDir()) / ("ppo_tests_" + std::to_string(getpid()) + "_" + name);
        std::filesystem::remove_all(dir);
        ASSERT_TRUE(std::filesystem::create_directories(dir)) << dir;
    }
    void TearDown() override {
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
    }
    std::string path(const std::string& file) const { return (dir / file).string(); }
};

inline std::vector<char> read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline void write_bytes(const std::string& path, const std::vector<char>& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
}

inline std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

inline std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

}  // namespace helpers

#endif  // PPO_TESTS_TEST_HELPERS_HPP
