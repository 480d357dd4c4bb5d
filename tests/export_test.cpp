// export_test.cpp: --export's header (tools/ppo_tools.hpp section 2.3) is the agent, to the last bit.
// For CartPole, Pendulum (stretched and clipped actions, normalized observations, relu and tanh)
// and Acrobot, a briefly trained agent is exported; the header, built alone with gcc -std=c99 and
// with g++ (-Wall -Wextra -pedantic -Werror, and once with -march=native, where the CPU has fused
// multiply-adds), is given every raw observation of 20 evaluation episodes, and must answer with
// the very action the agent takes (its greedy action as the environment gets it), bit for bit.
#include <gtest/gtest.h>

#include "config_agent.hpp"
#include "examples/acrobot.hpp"
#include "test_helpers.hpp"
#include "tools/ppo_tools.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

using helpers::read_text;
using helpers::TempDir;

struct CartPoleRelu : ppo::Defaults {
    using Env = ppo::CartPole;
    using Policy = ppo::Categorical<2>;
    using Actor = ppo::Mlp<4, 2, ppo::Activation::Relu, 128>;
    using Critic = ppo::Mlp<4, 1, ppo::Activation::Relu, 128>;
    static constexpr double learning_rate_actor = 1e-3;
};
struct AcrobotRelu : ppo::Defaults {
    using Env = ppo::Acrobot;
    using Policy = ppo::Categorical<3>;
    using Actor = ppo::Mlp<6, 3, ppo::Activation::Relu, 128>;
    using Critic = ppo::Mlp<6, 1, ppo::Activation::Relu, 128>;
    static constexpr bool normalize_observations = true;
};
template <ppo::Activation Hidden, bool Scale>
struct PendulumOf : ppo::ContinuousDefaults {
    using Env = ppo::Pendulum;
    using Policy = ppo::Gaussian<1>;
    using Actor = ppo::Mlp<3, 1, Hidden, 64, 64>;
    using Critic = ppo::Mlp<3, 1, Hidden, 64, 64>;
    static constexpr int num_envs = 4, num_steps = 256, num_minibatches = 8;
    static constexpr double learning_rate_actor = 3e-3;
    static constexpr bool scale_actions = Scale;
};

class Export : public TempDir {
protected:
    // Trains an agent of Config for two rollouts, exports it, and compares the header's actions
    // with the agent's over 20 evaluation episodes; returns the number of steps compared.
    template <class Config>
    long long compare(const std::string& name) {
        ppo_test::Agent<Config> agent(7);
        {
            auto trainer = std::make_unique<ppo_test::Trainer<Config>>(agent, 7);
            ppo::TrainOptions options;
            options.seed = 7;
            options.total_steps = 2 * Config::num_envs * Config::num_steps;
            options.early_stop = false;
            options.quiet = true;
            trainer->train(options);
        }
        const std::string header = path(name + ".h"), harness = path(name + "_main.c");
        EXPECT_EQ(ppo::write_file(header, ppo::policy_header(ppo::policy_export(agent, name + ", exported by tests/export_test.cpp"))), "");
        {
            std::FILE* f = std::fopen(harness.c_str(), "w");
            std::fprintf(f, "#include <stdio.h>\n#include \"%s.h\"\n"
                            "int main(void) {\n"
                            "    double observation[PPO_POLICY_OBS_DIM], action[PPO_POLICY_ACTION_SIZE];\n"
                            "    int i, n = PPO_POLICY_DISCRETE ? 1 : PPO_POLICY_ACTION_SIZE;\n"
                            "    for (;;) {\n"
                            "        for (i = 0; i < PPO_POLICY_OBS_DIM; ++i) if (scanf(\"%%la\", &observation[i]) != 1) return 0;\n"
                            "        ppo_policy_act(observation, action);\n"
                            "        for (i = 0; i < n; ++i) printf(i ? \" %%a\" : \"%%a\", action[i]);\n"
                            "        printf(\"\\n\");\n"
                            "    }\n"
                            "}\n", name.c_str());
            std::fclose(f);
        }
        // Every step of 20 evaluation episodes, as ppo::evaluate plays them: the raw observation,
        // and the action the environment gets.
        std::string observations, expected;
        typename ppo_test::Agent<Config>::Env env;
        long long steps = 0;
        char buf[64];
        for (int episode = 0; episode < 20; ++episode) {
            auto raw = env.reset(ppo::final_evaluation_seed(7) + std::uint64_t(episode));
            for (;;) {
                for (double x : raw) { std::snprintf(buf, sizeof buf, "%a ", x); observations += buf; }
                observations += "\n";
                const auto obs = agent.prepare(raw, false);
                std::array<double, ppo_test::Agent<Config>::Model::action_size> action{};
                ppo::deterministic_action(agent.model, obs.data(), action.data());
                const auto to_env = agent.env_action(action.data());
                for (std::size_t j = 0; j < to_env.size(); ++j) {
                    std::snprintf(buf, sizeof buf, j ? " %a" : "%a", to_env[j]);
                    expected += buf;
                }
                expected += "\n";
                ++steps;
                const auto step = env.step(to_env.data());
                raw = step.observation;
                if (step.terminated || step.truncated) break;
            }
        }
        const std::string input = path(name + "_observations.txt");
        helpers::write_bytes(input, std::vector<char>(observations.begin(), observations.end()));
        const std::string builds[][2] = {
            {"gcc -std=c99 -O2 -Wall -Wextra -pedantic -Werror -x c", "c99"},
            {"g++ -std=c++17 -O2 -Wall -Wextra -pedantic -Werror -x c++", "cxx"},
            {"gcc -std=c99 -O2 -march=native -Wall -Wextra -pedantic -Werror -x c", "c99_native"},
        };
        for (const auto& build : builds) {
            SCOPED_TRACE(build[0]);
            const std::string program = path(name + "_" + build[1]), output = program + ".txt";
            const std::string compile = build[0] + std::string(" -I") + dir.string() + " -o " + program + " " + harness + " 2>&1";
            EXPECT_EQ(std::system(compile.c_str()), 0) << compile;
            EXPECT_EQ(std::system((program + " < " + input + " > " + output).c_str()), 0);
            const std::string got = read_text(output);
            EXPECT_EQ(got.size(), expected.size());
            EXPECT_TRUE(got == expected) << "the first differing action: line "
                                         << std::count(expected.begin(), expected.begin() + std::distance(expected.begin(),
                                            std::mismatch(expected.begin(), expected.end(), got.begin(), got.end()).first), '\n') + 1;
        }
        return steps;
    }
};

TEST_F(Export, CartPoleRelu) { EXPECT_GT(compare<CartPoleRelu>("cartpole"), 200); }
TEST_F(Export, AcrobotReluWithNormalizedObservations) { EXPECT_GT(compare<AcrobotRelu>("acrobot"), 200); }
using PendulumReluStretched = PendulumOf<ppo::Activation::Relu, true>;
using PendulumTanhClipped = PendulumOf<ppo::Activation::Tanh, false>;
TEST_F(Export, PendulumReluStretched) { EXPECT_EQ(compare<PendulumReluStretched>("pendulum_relu"), 20 * 200); }
TEST_F(Export, PendulumTanhClipped) { EXPECT_EQ(compare<PendulumTanhClipped>("pendulum_tanh"), 20 * 200); }

}  // namespace
