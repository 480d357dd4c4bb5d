// ppo_pendulum.cpp: PPO learns Pendulum-v1 with a diagonal Gaussian policy.
//
//   make run-pendulum               train with the configuration below, then evaluate 100 episodes
//   ./ppo_pendulum --preset rltools RLtools' PPO Pendulum example, to compare speed and learning
//   ./ppo_pendulum --preset cleanrl CleanRL's ppo_continuous_action.py settings
//   ./ppo_pendulum --help           the flags
//
// Continuous control needs what the seed's best practices list: a Gaussian actor with a
// state-independent log_std, observation normalization, clipped actions, larger batches, and
// separate learning rates. All of it is a constant. The configuration starts from
// ppo::ContinuousDefaults (CleanRL's ppo_continuous_action.py, each value explained once in ppo.hpp
// section 13) and lists below what it changes, and the constants tutorial chapter 5 turns; a constant not
// listed can be added here to override its default. The presets are in examples/prebuilt/.
#include "ppo.hpp"
#include "tools/ppo_tools.hpp"
#include "examples/prebuilt/prebuilt.hpp"

using ppo::Activation;

// Chosen by measuring seeds 1 to 5 with `make bench-pendulum` and tutorial/experiment.sh (the
// README and tutorial/ give the figures). They start from RLtools' recipe (its rollout, gamma,
// networks and scaled actions) and change what measurement favoured: 4 epochs instead of 2, a
// critic learning three times faster than the actor, reward scaling, and early stopping.
struct PendulumConfig : ppo::ContinuousDefaults {
    using Env = ppo::Pendulum;

    // ---- the actor-critic --------------------------------------------------------------------------
    using Policy = ppo::Gaussian<1>;                          // one continuous action: the torque
    using Actor = ppo::Mlp<3, 1, Activation::Relu, 64, 64>;   // observation -> mean action
    using Critic = ppo::Mlp<3, 1, Activation::Relu, 64, 64>;  // observation -> V(s)
    static constexpr bool scale_actions = true;               // act in [-1, 1], stretched to [-2, 2]
    static constexpr double initial_log_std = 0.0;            // std 1 at first, on [-1, 1] (the default)
    // PyTorch's default uniform init instead of CleanRL's orthogonal one. Measured, seeds 1-10, with
    // the actor's gain 0.01 as CleanRL's: median 51,200 steps to solve, 9 of 10 solved, against
    // 47,104 and 9 of 10 with the uniform init; with both output gains 1, 57,344 and 10 of 10. So
    // the uniform init stays. (Commands: tutorial chapter 5.)
    static constexpr bool orthogonal_init = false;
    static constexpr double actor_last_layer_scale = 1.0;     // 1: PyTorch's default init

    // ---- the rollout -------------------------------------------------------------------------------
    static constexpr long long total_steps = 1000000;  // budget; early stop ends far sooner (the default)
    static constexpr int num_envs = 4;                  // pendulums side by side
    static constexpr int num_steps = 1024;              // steps per env per rollout (5 episodes each)
    static constexpr double gamma = 0.9;                // RLtools' and SB3-zoo's choice for Pendulum
    static constexpr double gae_lambda = 0.95;          // GAE's bias/variance knob (the default)

    // ---- the update --------------------------------------------------------------------------------
    static constexpr int update_epochs = 4;              // passes over each rollout (RLtools: 2)
    static constexpr int num_minibatches = 16;           // 256 samples each
    static constexpr double clip_range = 0.2;            // epsilon: how far the ratio may move (the default)
    static constexpr bool clip_value_loss = false;       // RLtools does not clip the value loss
    static constexpr double max_grad_norm = 0.0;         // 0: no gradient clipping
    static constexpr double learning_rate_actor = 1e-3;  // separate rates, the seed's practice:
    static constexpr double learning_rate_critic = 3e-3; // a faster critic (tutorial chapter 5 measures it)
    static constexpr bool anneal_lr = false;             // early stop ends training, not a schedule
    static constexpr double adam_eps = 1e-8;             // PyTorch's default

    // ---- normalization (the defaults, which tutorial chapter 10 turns off) --------------------------
    static constexpr bool normalize_observations = true;  // running mean/std, frozen at evaluation
    static constexpr bool normalize_rewards = true;       // divide by the std of the discounted return

    // ---- stopping and logging ----------------------------------------------------------------------
    static constexpr bool early_stop = true;             // stop once an evaluation is past -200
    static constexpr int eval_every_updates = 1;         // deterministic check after every update
    static constexpr int periodic_eval_episodes = 100;   // as many as the final evaluation
    static constexpr int log_every_episodes = 100;       // a progress line every 100 episodes
};

int main(int argc, char** argv) {
    const ppo::Options options = ppo::parse_options(argc, argv, {"rltools", "rltools-tanh", "cleanrl"});
    if (!options.preset.empty()) return ppo::run_preset(options, PendulumConfig::Env::name);  // examples/prebuilt/pendulum_*.cpp
    return ppo::run<PendulumConfig>(options);
}
