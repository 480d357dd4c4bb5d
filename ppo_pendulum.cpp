// ppo_pendulum.cpp: PPO learns Pendulum-v1 with a diagonal Gaussian policy.
//
//   make run-pendulum               train with the defaults below, then evaluate 100 episodes
//   ./ppo_pendulum --preset rltools RLtools' PPO Pendulum example, to compare speed and learning
//   ./ppo_pendulum --preset cleanrl CleanRL's ppo_continuous_action.py settings
//   ./ppo_pendulum --help           the flags
//
// Continuous control needs what the tutorial's best practices list: a Gaussian actor with a
// state-independent log_std, observation normalization, clipped actions, larger batches, and
// separate learning rates. All of it is a constant here.
#include "ppo.hpp"

using ppo::Activation;

// The defaults: chosen by measuring seeds 1 to 5 with `make bench-pendulum` and
// tutorial/experiment.sh (the README and the tutorial give the figures). They start from the
// RLtools preset below and change what measurement favoured: 4 epochs instead of 2, a critic
// learning three times faster than the actor, reward scaling (seeds 1-10: median 55k steps to
// solve with it, 70k without), and early stopping.
struct PendulumConfig {
    using Env = ppo::Pendulum;

    // ---- the actor-critic --------------------------------------------------------------------------
    using Actor = ppo::Mlp<3, 1, Activation::Relu, 64, 64>;   // observation -> mean action
    using Critic = ppo::Mlp<3, 1, Activation::Relu, 64, 64>;  // observation -> V(s)
    using Model = ppo::ActorCritic<ppo::Gaussian<1>, Actor, Critic>;
    static constexpr bool scale_actions = true;               // act in [-1, 1], stretched to [-2, 2]
    static constexpr double initial_log_std = 0.0;            // std 1 at first, on [-1, 1]
    // Weights: PyTorch's default uniform init (false) or CleanRL's orthogonal one (true: ppo.hpp
    // section 3; gain sqrt(2) in the hidden layers, the last-layer scales as the output gains, biases
    // 0). Measured, seeds 1-10, with the actor's gain 0.01 as CleanRL's: median 51,200 steps to
    // solve, 9 of 10 solved, against 47,104 and 9 of 10 with the uniform init; with both output
    // gains 1, 57,344 and 10 of 10. So the uniform init stays. (Commands: tutorial chapter 5.)
    static constexpr bool orthogonal_init = false;
    static constexpr double actor_last_layer_scale = 1.0;     // 1: PyTorch's default init
    static constexpr double critic_last_layer_scale = 1.0;    // the same for the critic's last layer

    // ---- the rollout -------------------------------------------------------------------------------
    static constexpr long long total_steps = 1000000;  // budget; early stop ends far sooner
    static constexpr int num_envs = 4;                  // pendulums side by side
    static constexpr int num_steps = 1024;              // steps per env per rollout (5 episodes each)
    static constexpr double gamma = 0.9;                // RLtools' and SB3-zoo's choice for Pendulum
    static constexpr double gae_lambda = 0.95;          // GAE's bias/variance knob

    // ---- the update --------------------------------------------------------------------------------
    static constexpr int update_epochs = 4;              // passes over each rollout (RLtools: 2)
    static constexpr int num_minibatches = 16;           // 256 samples each
    static constexpr double clip_range = 0.2;            // epsilon: how far the ratio may move
    static constexpr double entropy_coef = 0.0;          // the Gaussian's std explores on its own
    static constexpr double value_coef = 0.5;            // weight of the critic's loss
    static constexpr bool clip_value_loss = false;       // RLtools does not clip the value loss
    static constexpr bool normalize_advantages = true;   // per minibatch
    static constexpr bool advantage_std_unbiased = true; // their std over n - 1, as torch.std
    static constexpr bool bootstrap_truncated = true;    // the time limit bootstraps from V(last state)
    static constexpr double max_grad_norm = 0.0;         // 0: no gradient clipping
    static constexpr double learning_rate_actor = 1e-3;  // separate rates, the tutorial's practice:
    static constexpr double learning_rate_critic = 3e-3; // a faster critic (measured: 49k steps vs 61k)
    static constexpr bool anneal_lr = false;             // early stop ends training, not a schedule
    static constexpr double adam_eps = 1e-8;             // PyTorch's default
    static constexpr double adam_eps_sqrt = 0.0;         // no floor under Adam's sqrt (PyTorch)
    static constexpr double target_kl = 0.0;             // 0: no early stop on KL

    // ---- normalization -----------------------------------------------------------------------------
    static constexpr bool normalize_observations = true;  // running mean/std, frozen at evaluation
    static constexpr int obs_stats_warmup_rollouts = 0;   // 0: the statistics follow all of training
    static constexpr bool normalize_rewards = true;       // divide by the std of the discounted return
    static constexpr double obs_clip = 10.0;              // bound of a normalized observation
    static constexpr double reward_clip = 10.0;           // bound of a scaled reward

    // ---- stopping and logging ----------------------------------------------------------------------
    static constexpr bool early_stop = true;             // stop once an evaluation is past -200
    static constexpr int eval_every_updates = 1;         // deterministic check after every update
    static constexpr int periodic_eval_episodes = 100;   // as many as the final evaluation
    static constexpr int log_every_episodes = 100;       // a progress line every 100 episodes
};

// A preset is the defaults above and its differences: each one derives from PendulumConfig and
// lists only what it changes, so it reads as that list.

// RLtools' PPO Pendulum example (src/rl/environments/pendulum/ppo/cpu/training.cpp, its MEDIUM
// mode), for a like-for-like comparison of speed and of what it learns: 4 x 1024 steps per
// rollout, minibatches of 256, 2 epochs, gamma 0.9, two hidden layers of 64, initial std 2 on
// actions in [-1, 1], no entropy bonus; RLtools' loop runs steps 0 to 74 (STEP_LIMIT =
// 300000 / 4096 + 1 = 74, and it stops once the step count exceeds it): 75 rollouts. Its
// observation statistics come from one warm-up rollout of the initial policy, then stay frozen.
// Its PPO divides the advantages' spread by n, gives a step cut by the time limit advantage 0,
// and its critic's loss is 0.5 * MSE; its Adam (PyTorch's constants) floors the corrected
// second moment at 1e-8 under the square root. RLtools' example does not set the activation, and
// its loop's default (rl/algorithms/ppo/loop/core/config.h) is relu: `--preset rltools` is that.
// `--preset rltools-tanh` is the same with tanh, as the issue describing the preset reads it.
// Left different: RLtools computes in float32 with its own random numbers, and its Pendulum's
// reward charges the unclipped action (0.001 * (2a)^2), where Gymnasium's, ours, clips it first.
// Measured (`./ppo_pendulum --preset rltools --eval-episodes 1000 --quiet --seed N`, N = 0..9):
// median final return -185.9, 8 of 10 seeds better than -200; RLtools' own binary, seeds 0-9 in
// the same sitting: median -181.8, 8 of 10.
// What it shares with the defaults (the rollout's shape, gamma, lambda, the clip range, the
// actor's learning rate, ...) is not repeated below.
template <Activation HiddenActivation>
struct RLtoolsPreset : PendulumConfig {
    using Actor = ppo::Mlp<3, 1, HiddenActivation, 64, 64>;
    using Critic = ppo::Mlp<3, 1, HiddenActivation, 64, 64>;
    using Model = ppo::ActorCritic<ppo::Gaussian<1>, Actor, Critic>;
    static constexpr double initial_log_std = 0.69314718055994531;  // log(2): std 2
    static constexpr long long total_steps = 307200;  // 75 rollouts: RLtools' steps 0 to 74
    static constexpr int update_epochs = 2;
    static constexpr double value_coef = 1.0;                // its critic's loss is 0.5 * MSE
    static constexpr bool advantage_std_unbiased = false;    // RLtools divides the advantages' spread by n
    static constexpr bool bootstrap_truncated = false;       // RLtools: a cut step's advantage is 0
    static constexpr double learning_rate_critic = 1e-3;     // one rate for both
    static constexpr double adam_eps_sqrt = 1e-8;            // RLtools' floor under Adam's sqrt
    static constexpr int obs_stats_warmup_rollouts = 1;      // statistics of one rollout, then frozen
    static constexpr bool normalize_observations = true;     // RLtools normalizes; the warm-up needs it
    static constexpr bool normalize_rewards = false;
    static constexpr double obs_clip = 1e9, reward_clip = 1e9;  // RLtools does not clip
    static constexpr bool early_stop = false;
};

// CleanRL's ppo_continuous_action.py, its defaults (written for MuJoCo) on Pendulum-v1: two
// hidden layers of 64 tanh units, orthogonal init (gains sqrt(2), 0.01 for the actor, 1 for the
// critic), a state-independent log std starting at 0 (as the defaults), one environment of 2048
// steps, 10 epochs of 32 minibatches, gamma 0.99, lambda 0.95, clip 0.2, no entropy bonus, value
// coefficient 0.5 with the clipped value loss, one Adam (lr 3e-4 annealed to 0, eps 1e-5),
// gradients clipped to norm 0.5, and its wrappers: ClipAction (actions clipped to [-2, 2], not
// scaled), NormalizeObservation with observations clipped to +-10, NormalizeReward (gamma 0.99)
// with rewards clipped to +-10. Where this is not exactly CleanRL:
//  - CleanRL runs total_timesteps // batch = 488 iterations (999,424 steps); the budget here is
//    that, since the trainer rounds up to whole rollouts (1,000,000 would give 489).
//  - CleanRL's done is terminated or truncated, so the 200-step time limit, Pendulum's only end,
//    is treated as a termination: no bootstrap. Here a truncated episode is bootstrapped from
//    V(final observation) (ppo.hpp section 6); there is no switch to do otherwise.
//  - CleanRL computes in float32 (torch.Tensor, and Pendulum-v1's observations are float32);
//    everything here is double. The wrappers' statistics (count 1e-4, epsilon 1e-8, updated on
//    every step and reset, the return reset only by a termination) are ppo.hpp section 12's.
//  - CleanRL's evaluation samples actions from the policy; this program's takes the mean, with the
//    observation statistics frozen. And no early stop, as CleanRL trains the whole budget.
struct CleanRLPreset : PendulumConfig {
    using Actor = ppo::Mlp<3, 1, Activation::Tanh, 64, 64>;
    using Critic = ppo::Mlp<3, 1, Activation::Tanh, 64, 64>;
    using Model = ppo::ActorCritic<ppo::Gaussian<1>, Actor, Critic>;
    static constexpr bool scale_actions = false;            // ClipAction
    static constexpr bool orthogonal_init = true;
    static constexpr double actor_last_layer_scale = 0.01;  // the critic's gain is 1, as the defaults
    static constexpr long long total_steps = 488 * 2048;
    static constexpr int num_envs = 1, num_steps = 2048;
    static constexpr double gamma = 0.99;
    static constexpr int update_epochs = 10, num_minibatches = 32;
    static constexpr bool clip_value_loss = true;
    static constexpr double max_grad_norm = 0.5;
    static constexpr double learning_rate_actor = 3e-4, learning_rate_critic = 3e-4;
    static constexpr bool anneal_lr = true;
    static constexpr double adam_eps = 1e-5;
    static constexpr bool early_stop = false;
};

int main(int argc, char** argv) {
    const ppo::Options options = ppo::parse_options(argc, argv, {"rltools", "rltools-tanh", "cleanrl"});
    if (options.preset == "rltools") return ppo::run<RLtoolsPreset<Activation::Relu>>(options);
    if (options.preset == "rltools-tanh") return ppo::run<RLtoolsPreset<Activation::Tanh>>(options);
    if (options.preset == "cleanrl") return ppo::run<CleanRLPreset>(options);
    return ppo::run<PendulumConfig>(options);
}
