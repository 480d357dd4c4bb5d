// ppo_cartpole.cpp: PPO learns CartPole-v1 with a categorical policy.
//
//   make run                    train with the configuration below, then evaluate 100 episodes
//   ./ppo_cartpole --help       the flags (seed, budget, render, save/load, CSV, SVG plot)
//   ./ppo_cartpole --preset cleanrl   CleanRL's ppo.py settings (examples/prebuilt/cartpole_cleanrl.cpp)
//
// Every hyperparameter is a constant. The configuration starts from ppo::Defaults (CleanRL's
// ppo.py, each value explained once in ppo.hpp section 13) and lists below what it changes, and
// the constants tutorial chapter 5 turns. Change one, `make run` again (a rebuild of this file alone: the
// rest of the program is compiled once), and watch what happens; a constant not listed can be added
// here to override its default.
// "Measured" means chosen by timing seeds 1 to 5 with `make bench` on the 2-core machine the README names.
#include "ppo.hpp"
#include "tools/ppo_tools.hpp"
#include "examples/prebuilt/prebuilt.hpp"

struct CartPoleConfig : ppo::Defaults {
    using Env = ppo::CartPole;

    // ---- the actor-critic: two networks that read the 4 numbers of the observation -------------
    // The seed's ActorCritic: one hidden layer of 128 relu units each. CleanRL's are 64-64 tanh
    // (`--preset cleanrl`): a forward pass of ours is 6x fewer multiplies, and relu costs nothing
    // (tutorial chapter 5 measures both).
    static constexpr auto activation = ppo::Activation::Relu;  // after each hidden layer
    using Policy = ppo::Categorical<2>;              // a choice between 2 actions: push left, push right
    using Actor = ppo::Mlp<4, 2, activation, 128>;   // observation -> 2 logits
    using Critic = ppo::Mlp<4, 1, activation, 128>;  // observation -> V(s)

    // ---- what tutorial chapter 5 turns (the rest is ppo::Defaults) ---------------------------
    static constexpr int num_steps = 128;              // steps per env per rollout (the default)
    static constexpr double gae_lambda = 0.95;         // GAE's bias/variance knob (the default; 1 = the seed's)
    static constexpr int update_epochs = 4;            // passes over each rollout (the default; the seed: 5)
    static constexpr int num_minibatches = 4;          // minibatches per pass (the default)
    static constexpr double clip_range = 0.2;          // epsilon: how far the ratio may move (the default)
    static constexpr double entropy_coef = 0.01;       // exploration bonus (the default)
    static constexpr double learning_rate_actor = 1e-3;   // changed: CleanRL's 2.5e-4 is slower here
    static constexpr double learning_rate_critic = 1e-3;  // the same: one rate, as the seed's optimizer

    // ---- initialization: changed -------------------------------------------------------------
    // PyTorch's default uniform init instead of CleanRL's orthogonal one. Measured, seeds 1-10,
    // with the actor's gain 0.01 as CleanRL's: median 17,920 steps to solve, 10 of 10 solved, the
    // same as the uniform init's 17,920 and 10 of 10 (means 22,016 and 22,272); with both output
    // gains 1, 19,200. A tie: the tutorial's init stays. (Commands: tutorial chapter 5.)
    static constexpr bool orthogonal_init = false;
    static constexpr double actor_last_layer_scale = 1.0;  // 1: PyTorch's default init throughout

    // ---- stopping: changed -------------------------------------------------------------------
    static constexpr bool early_stop = true;  // stop once a periodic evaluation solves it (every 5 updates, 20 episodes)
};

int main(int argc, char** argv) {
    const ppo::Options options = ppo::parse_options(argc, argv, {"cleanrl"});
    if (!options.preset.empty()) return ppo::run_preset(options, CartPoleConfig::Env::name);  // cleanrl: examples/prebuilt/cartpole_cleanrl.cpp
    return ppo::run<CartPoleConfig>(options);
}
