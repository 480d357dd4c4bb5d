// examples/ppo_acrobot.cpp: PPO learns Acrobot-v1 with a categorical policy over three torques.
//
//   make run-acrobot            train with the defaults below, then evaluate 100 episodes
//   ./ppo_acrobot --help        the flags (seed, budget, render, save/load, CSV, SVG plot)
//
// The third environment, added as tutorial/09-adding-an-environment.md tells. Its configuration is
// ppo_cartpole.cpp's (CleanRL's ppo.py, ppo::Defaults, with a faster learning rate) except two,
// both measured on seeds 1 to 10 (the chapter gives the commands): reward scaling, and 100 episodes
// per periodic evaluation instead of 20.
#include "ppo.hpp"
#include "examples/acrobot.hpp"  // the environment, ppo::Acrobot: a header of its own, as yours would be
#include "tools/ppo_tools.hpp"
#include "examples/prebuilt/prebuilt.hpp"

struct AcrobotConfig : ppo::Defaults {
    using Env = ppo::Acrobot;

    // ---- the actor-critic: two networks that read the 6 numbers of the observation -------------
    // ppo_cartpole.cpp's: one hidden layer of 128 relu units each (CleanRL: 64-64 tanh).
    static constexpr auto activation = ppo::Activation::Relu;  // after each hidden layer
    using Policy = ppo::Categorical<3>;              // three torques: -1, 0, +1
    using Actor = ppo::Mlp<6, 3, activation, 128>;   // observation -> 3 logits
    using Critic = ppo::Mlp<6, 1, activation, 128>;  // observation -> V(s)

    // ---- what ppo_cartpole.cpp changes too -----------------------------------------------------
    static constexpr double learning_rate_actor = 1e-3;   // CleanRL's 2.5e-4 needs ~3x the steps here
    static constexpr double learning_rate_critic = 1e-3;  // the same: one rate, as the seed's optimizer
    static constexpr bool orthogonal_init = false;         // PyTorch's default uniform init (see ppo_cartpole.cpp)
    static constexpr double actor_last_layer_scale = 1.0;  // 1: PyTorch's default init throughout
    static constexpr bool early_stop = true;               // stop once a periodic evaluation solves it

    // ---- and what Acrobot changes, measured (tutorial chapter 9) -------------------------------
    static constexpr bool normalize_observations = false;  // the default; with it, most seeds never learn
    static constexpr bool normalize_rewards = true;         // -1 a step: returns near -100, scaled to ~1
    static constexpr int periodic_eval_episodes = 100;      // per check: with 20, a lucky check stops too soon
};

int main(int argc, char** argv) {
    const ppo::Options options = ppo::parse_options(argc, argv);
    return ppo::run<AcrobotConfig>(options);
}
