// examples/prebuilt/pendulum_rltools.cpp: `./ppo_pendulum --preset rltools` and `--preset rltools-tanh`.
//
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
// How it compares with RLtools' own binary, seeds 0-9 (final returns, and the commands): the
// README's "Against RLtools" table, whose rows for this preset `make check-numbers` re-runs.
// Every constant that differs from ppo::ContinuousDefaults is listed below.
#include "ppo.hpp"
#include "examples/prebuilt/prebuilt.hpp"

namespace {
template <ppo::Activation HiddenActivation>
struct RLtoolsPendulum : ppo::ContinuousDefaults {
    using Env = ppo::Pendulum;
    using Policy = ppo::Gaussian<1>;
    using Actor = ppo::Mlp<3, 1, HiddenActivation, 64, 64>;
    using Critic = ppo::Mlp<3, 1, HiddenActivation, 64, 64>;
    static constexpr bool scale_actions = true;                    // actions in [-1, 1], stretched to [-2, 2]
    static constexpr double initial_log_std = 0.69314718055994531;  // log(2): std 2
    static constexpr bool orthogonal_init = false;                 // its own init: PyTorch's uniform one here
    static constexpr double actor_last_layer_scale = 1.0;
    static constexpr long long total_steps = 307200;  // 75 rollouts: RLtools' steps 0 to 74
    static constexpr int num_envs = 4, num_steps = 1024;
    static constexpr double gamma = 0.9;
    static constexpr int update_epochs = 2, num_minibatches = 16;
    static constexpr double value_coef = 1.0;                // its critic's loss is 0.5 * MSE
    static constexpr bool clip_value_loss = false;
    static constexpr bool advantage_std_unbiased = false;    // RLtools divides the advantages' spread by n
    static constexpr bool bootstrap_truncated = false;       // RLtools: a cut step's advantage is 0
    static constexpr double max_grad_norm = 0.0;
    static constexpr double learning_rate_actor = 1e-3, learning_rate_critic = 1e-3;  // one rate for both
    static constexpr bool anneal_lr = false;
    static constexpr double adam_eps = 1e-8;                 // PyTorch's constants,
    static constexpr double adam_eps_sqrt = 1e-8;            // and RLtools' floor under Adam's sqrt
    static constexpr int obs_stats_warmup_rollouts = 1;      // statistics of one rollout, then frozen
    static constexpr bool normalize_rewards = false;
    static constexpr double obs_clip = 1e9, reward_clip = 1e9;  // RLtools does not clip
    static constexpr int eval_every_updates = 1;             // for --live-replay; no early stop
    static constexpr int log_every_episodes = 100;
};
}  // namespace

int presets::pendulum_rltools(const ppo::Options& options) { return ppo::run<RLtoolsPendulum<ppo::Activation::Relu>>(options); }
int presets::pendulum_rltools_tanh(const ppo::Options& options) { return ppo::run<RLtoolsPendulum<ppo::Activation::Tanh>>(options); }

// Registered, so that --load of a checkpoint this preset saved finds it by its sizes (tools/ppo_tools.hpp).
namespace {
const ppo::RegisterPreset registered_rltools{{"rltools", ppo::Pendulum::name, ppo::checkpoint_fits<ppo::ShapeOf<RLtoolsPendulum<ppo::Activation::Relu>>>, presets::pendulum_rltools,
                                   ppo::hyperparameters<RLtoolsPendulum<ppo::Activation::Relu>>}};
const ppo::RegisterPreset registered_rltools_tanh{{"rltools-tanh", ppo::Pendulum::name, ppo::checkpoint_fits<ppo::ShapeOf<RLtoolsPendulum<ppo::Activation::Tanh>>>, presets::pendulum_rltools_tanh,
                                   ppo::hyperparameters<RLtoolsPendulum<ppo::Activation::Tanh>>}};
}  // namespace
