// examples/ppo_acrobot.cpp: PPO learns Acrobot-v1 with a categorical policy over three torques.
//
//   make run-acrobot            train with the defaults below, then evaluate 100 episodes
//   ./ppo_acrobot --help        the flags (seed, budget, render, save/load, CSV, SVG plot)
//
// The third environment, added as tutorial/09-adding-an-environment.md tells. Every hyperparameter
// is a constant here, in ppo_cartpole.cpp's order, and they are ppo_cartpole.cpp's (CleanRL's
// ppo.py, with a faster learning rate) except two, both measured on seeds 1 to 10 (the chapter
// gives the commands): reward scaling, and 100 episodes per periodic evaluation instead of 20.
#include "ppo.hpp"

struct AcrobotConfig {
    using Env = ppo::Acrobot;

    // ---- the actor-critic: two networks that read the 6 numbers of the observation -------------
    // ppo_cartpole.cpp's: one hidden layer of 128 relu units each (CleanRL: 64-64 tanh).
    static constexpr auto activation = ppo::Activation::Relu;  // after each hidden layer
    using Actor = ppo::Mlp<6, 3, activation, 128>;   // observation -> 3 logits
    using Critic = ppo::Mlp<6, 1, activation, 128>;  // observation -> V(s)
    using Model = ppo::ActorCritic<ppo::Categorical<3>, Actor, Critic>;

    // ---- the rollout ---------------------------------------------------------------------------
    static constexpr long long total_steps = 500000;  // budget of environment steps (CleanRL: 500k)
    static constexpr int num_envs = 4;                 // acrobots played side by side (CleanRL: 4)
    static constexpr int num_steps = 128;              // steps per env per rollout (CleanRL: 128)
    static constexpr double gamma = 0.99;              // discount: how far ahead rewards count
    static constexpr double gae_lambda = 0.95;         // GAE's bias/variance knob (1 = the tutorial's)

    // ---- the update ----------------------------------------------------------------------------
    static constexpr int update_epochs = 4;             // passes over each rollout (CleanRL: 4)
    static constexpr int num_minibatches = 4;           // minibatches per pass (CleanRL: 4)
    static constexpr double clip_range = 0.2;           // epsilon: how far the ratio may move
    static constexpr double entropy_coef = 0.01;        // exploration bonus (CleanRL: 0.01)
    static constexpr double value_coef = 0.5;           // weight of the critic's loss
    static constexpr bool clip_value_loss = true;       // CleanRL's clipped value loss
    static constexpr bool normalize_advantages = true;  // per minibatch (the tutorial's best practice)
    static constexpr bool advantage_std_unbiased = true;  // their std over n - 1, as torch.std
    static constexpr bool bootstrap_truncated = true;   // a time limit bootstraps from V(where it cut)
    static constexpr double max_grad_norm = 0.5;        // global gradient-norm clip (0: off)
    static constexpr double learning_rate_actor = 1e-3;   // CleanRL's 2.5e-4 needs ~3x the steps here
    static constexpr double learning_rate_critic = 1e-3;  // the same: one optimizer, as the tutorial
    static constexpr bool anneal_lr = true;             // decay the rates linearly to 0 over the budget
    static constexpr double adam_eps = 1e-5;            // CleanRL's Adam epsilon
    static constexpr double adam_eps_sqrt = 0.0;        // no floor under Adam's sqrt (PyTorch)
    static constexpr double target_kl = 0.0;            // stop an update's epochs past this KL (0: off)

    // ---- initialization and normalization ------------------------------------------------------
    static constexpr bool orthogonal_init = false;          // PyTorch's default uniform init (see ppo_cartpole.cpp)
    static constexpr double actor_last_layer_scale = 1.0;   // 1: PyTorch's default init throughout
    static constexpr double critic_last_layer_scale = 1.0;  // the same for the critic's last layer
    static constexpr double initial_log_std = 0.0;          // unused: the policy is categorical
    static constexpr bool scale_actions = false;            // unused: the policy is categorical
    static constexpr bool normalize_observations = false;   // measured: with it, most seeds never learn
    static constexpr int obs_stats_warmup_rollouts = 0;     // unused: no observation normalization
    static constexpr bool normalize_rewards = true;         // -1 a step: returns near -100, scaled to ~1
    static constexpr double obs_clip = 10.0;                // bound of a normalized observation
    static constexpr double reward_clip = 10.0;             // bound of a scaled reward

    // ---- stopping and logging ------------------------------------------------------------------
    static constexpr bool early_stop = true;           // stop once a periodic evaluation solves it
    static constexpr int eval_every_updates = 5;       // how often to check (deterministic policy)
    static constexpr int periodic_eval_episodes = 100; // per check: with 20, a lucky check stops too soon
    static constexpr int log_every_episodes = 50;      // the tutorial prints every 50 episodes
};

int main(int argc, char** argv) {
    const ppo::Options options = ppo::parse_options(argc, argv);
    return ppo::run<AcrobotConfig>(options);
}
