// ppo_cartpole.cpp: PPO learns CartPole-v1 with a categorical policy.
//
//   make run                    train with the defaults below, then evaluate 100 episodes
//   ./ppo_cartpole --help       the flags (seed, budget, render, save/load, CSV, SVG plot)
//   ./ppo_cartpole --preset cleanrl   CleanRL's ppo.py settings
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
    static constexpr bool advantage_std_unbiased = true;  // their std over n - 1, as torch.std
    static constexpr bool bootstrap_truncated = true;   // a time limit bootstraps from V(where it cut)
    static constexpr double max_grad_norm = 0.5;        // global gradient-norm clip (0: off)
    static constexpr double learning_rate_actor = 1e-3;   // Adam's step; CleanRL's 2.5e-4 is slower here
    static constexpr double learning_rate_critic = 1e-3;  // the same: one optimizer, as the tutorial
    static constexpr bool anneal_lr = true;             // decay the rates linearly to 0 over the budget
    static constexpr double adam_eps = 1e-5;            // CleanRL's Adam epsilon
    static constexpr double adam_eps_sqrt = 0.0;        // no floor under Adam's sqrt (PyTorch)
    static constexpr double target_kl = 0.0;            // stop an update's epochs past this KL (0: off)

    // ---- initialization and normalization ------------------------------------------------------
    // Weights: PyTorch's default uniform init (false) or CleanRL's orthogonal one (true: ppo.hpp
    // section 3; gain sqrt(2) in the hidden layers, the last-layer scales as the output gains, biases
    // 0). Measured, seeds 1-10, with the actor's gain 0.01 as CleanRL's: median 17,920 steps to
    // solve, 10 of 10 solved, the same as the uniform init's 17,920 and 10 of 10 (means 22,016 and
    // 22,272); with both output gains 1, 19,200. A tie: the uniform init stays. (Commands: tutorial ch. 5.)
    static constexpr bool orthogonal_init = false;
    static constexpr double actor_last_layer_scale = 1.0;   // 1: PyTorch's default init throughout
    static constexpr double critic_last_layer_scale = 1.0;  // the same for the critic's last layer
    static constexpr double initial_log_std = 0.0;          // unused: the policy is categorical
    static constexpr bool scale_actions = false;            // unused: the policy is categorical
    static constexpr bool normalize_observations = false;   // CartPole's numbers are already small
    static constexpr int obs_stats_warmup_rollouts = 0;     // unused: no observation normalization
    static constexpr bool normalize_rewards = false;        // rewards are all 1: nothing to scale
    static constexpr double obs_clip = 10.0;                // bound of a normalized observation
    static constexpr double reward_clip = 10.0;             // bound of a scaled reward

    // ---- stopping and logging ------------------------------------------------------------------
    static constexpr bool early_stop = true;           // stop once a periodic evaluation solves it
    static constexpr int eval_every_updates = 5;       // how often to check (deterministic policy)
    static constexpr int periodic_eval_episodes = 20;  // episodes per check
    static constexpr int log_every_episodes = 50;      // the tutorial prints every 50 episodes
};

// A preset is the defaults above and its differences: it derives from CartPoleConfig and lists
// only what it changes.

// CleanRL's ppo.py, its defaults (which are for CartPole-v1): two hidden layers of 64 tanh units,
// orthogonal init (gains sqrt(2), 0.01 for the actor, 1 for the critic), one Adam at 2.5e-4
// annealed to 0 (eps 1e-5), 4 environments x 128 steps, 4 epochs of 4 minibatches, gamma 0.99,
// lambda 0.95, clip 0.2, entropy 0.01, value 0.5 with the clipped value loss, gradients clipped
// to norm 0.5, no target KL, 500,000 steps, no early stop. Where this is not exactly CleanRL:
//  - CleanRL runs total_timesteps // batch = 976 updates (499,712 steps); the budget here is that,
//    since the trainer rounds up to whole rollouts (500,000 would give 977).
//  - ppo.py uses gym's done, which is true at the 500-step time limit too: a truncated episode is
//    treated as terminated, with no bootstrap. Here it is bootstrapped from V(final observation)
//    (ppo.hpp section 6); there is no switch to do otherwise.
//  - CleanRL computes in float32; everything here is double. Its evaluation samples actions; this
//    program's takes the most likely one.
struct CleanRLPreset : CartPoleConfig {
    using Actor = ppo::Mlp<4, 2, ppo::Activation::Tanh, 64, 64>;
    using Critic = ppo::Mlp<4, 1, ppo::Activation::Tanh, 64, 64>;
    using Model = ppo::ActorCritic<ppo::Categorical<2>, Actor, Critic>;
    static constexpr bool orthogonal_init = true;
    static constexpr double actor_last_layer_scale = 0.01;  // the critic's gain is 1, as the defaults
    static constexpr double learning_rate_actor = 2.5e-4, learning_rate_critic = 2.5e-4;
    static constexpr long long total_steps = 976 * 512;
    static constexpr bool early_stop = false;
};

int main(int argc, char** argv) {
    const ppo::Options options = ppo::parse_options(argc, argv, {"cleanrl"});
    if (options.preset == "cleanrl") return ppo::run<CleanRLPreset>(options);
    return ppo::run<CartPoleConfig>(options);
}
