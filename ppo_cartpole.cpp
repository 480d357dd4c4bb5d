// ppo_cartpole.cpp: PPO learns CartPole-v1 with a categorical policy.
//
//   make run                    train with the defaults below, then evaluate 100 episodes
//   ./ppo_cartpole --help       the flags (seed, budget, render, save/load, CSV, SVG plot)
//
// Every hyperparameter is a constant here; change one, `make run` again, and watch what happens.
// Where a default comes from is said beside it; "measured" means chosen by timing seeds 1 to 5 with
// `make bench` on the 2-core machine the README names.
#include "ppo.hpp"

struct CartPoleConfig {
    using Env = ppo::CartPole;

    // ---- the actor-critic: two networks that read the 4 numbers of the observation -------------
    // The tutorial's ActorCritic: one hidden layer of 128 relu units each. Measured against
    // CleanRL's 64-64 tanh (make bench, seeds 1-5): it solves in fewer seconds (0.29 s vs 0.47 s
    // median) though in more steps (20,480 vs 15,360): a forward pass is 6x fewer multiplies and
    // relu costs nothing. To try CleanRL's, set the activation to Tanh and the widths to 64, 64.
    static constexpr auto activation = ppo::Activation::Relu;  // after each hidden layer
    using Actor = ppo::Mlp<4, 2, activation, 128>;   // observation -> 2 logits
    using Critic = ppo::Mlp<4, 1, activation, 128>;  // observation -> V(s)
    using Model = ppo::ActorCritic<ppo::Categorical<2>, Actor, Critic>;

    // ---- the rollout ---------------------------------------------------------------------------
    static constexpr long long total_steps = 500000;  // budget of environment steps (CleanRL: 500k)
    static constexpr int num_envs = 4;                 // CartPoles played side by side (CleanRL: 4)
    static constexpr int num_steps = 128;              // steps per env per rollout (CleanRL: 128)
    static constexpr double gamma = 0.99;              // discount: how far ahead rewards count
    static constexpr double gae_lambda = 0.95;         // GAE's bias/variance knob (1 = the tutorial's)

    // ---- the update ----------------------------------------------------------------------------
    static constexpr int update_epochs = 4;             // passes over each rollout (tutorial: 5)
    static constexpr int num_minibatches = 4;           // minibatches per pass (CleanRL: 4)
    static constexpr double clip_range = 0.2;           // epsilon: how far the ratio may move
    static constexpr double entropy_coef = 0.01;        // exploration bonus (CleanRL: 0.01)
    static constexpr double value_coef = 0.5;           // weight of the critic's loss
    static constexpr bool clip_value_loss = true;       // CleanRL's clipped value loss
    static constexpr bool normalize_advantages = true;  // per minibatch (the tutorial's best practice)
    static constexpr double max_grad_norm = 0.5;        // global gradient-norm clip (0: off)
    static constexpr double learning_rate_actor = 1e-3;   // Adam's step; CleanRL's 2.5e-4 is slower here
    static constexpr double learning_rate_critic = 1e-3;  // the same: one optimizer, as the tutorial
    static constexpr bool anneal_lr = true;             // decay the rates linearly to 0 over the budget
    static constexpr double adam_eps = 1e-5;            // CleanRL's Adam epsilon
    static constexpr double target_kl = 0.0;            // stop an update's epochs past this KL (0: off)

    // ---- initialization and normalization ------------------------------------------------------
    static constexpr bool orthogonal_init = false;          // PyTorch's default uniform init (see below)
    static constexpr double actor_last_layer_scale = 1.0;   // 1: PyTorch's default init throughout
    static constexpr double critic_last_layer_scale = 1.0;  // the same for the critic's last layer
    static constexpr double initial_log_std = 0.0;          // unused: the policy is categorical
    static constexpr bool scale_actions = false;            // unused: the policy is categorical
    static constexpr bool normalize_observations = false;   // CartPole's numbers are already small
    static constexpr bool normalize_rewards = false;        // rewards are all 1: nothing to scale
    static constexpr double obs_clip = 10.0;                // bound of a normalized observation
    static constexpr double reward_clip = 10.0;             // bound of a scaled reward

    // ---- stopping and logging ------------------------------------------------------------------
    static constexpr bool early_stop = true;           // stop once a periodic evaluation solves it
    static constexpr int eval_every_updates = 5;       // how often to check (deterministic policy)
    static constexpr int periodic_eval_episodes = 20;  // episodes per check
    static constexpr int log_every_episodes = 50;      // the tutorial prints every 50 episodes
};

int main(int argc, char** argv) {
    const ppo::Options options = ppo::parse_options(argc, argv);
    return ppo::run<CartPoleConfig>(options);
}
