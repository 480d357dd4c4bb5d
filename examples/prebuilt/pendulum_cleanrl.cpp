// examples/prebuilt/pendulum_cleanrl.cpp: `./ppo_pendulum --preset cleanrl`.
//
// CleanRL's ppo_continuous_action.py, its defaults (written for MuJoCo) on Pendulum-v1: two
// hidden layers of 64 tanh units, orthogonal init (gains sqrt(2), 0.01 for the actor, 1 for the
// critic), a state-independent log std starting at 0 (as the defaults), one environment of 2048
// steps, 10 epochs of 32 minibatches, gamma 0.99, lambda 0.95, clip 0.2, no entropy bonus, value
// coefficient 0.5 with the clipped value loss, one Adam (lr 3e-4 annealed linearly, eps 1e-5),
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
// ppo::ContinuousDefaults are that file's defaults; what the recipe adds is its networks and budget.
#include "ppo.hpp"
#include "examples/prebuilt/prebuilt.hpp"

namespace {
struct CleanRLPendulum : ppo::ContinuousDefaults {
    using Env = ppo::Pendulum;
    using Policy = ppo::Gaussian<1>;
    using Actor = ppo::Mlp<3, 1, ppo::Activation::Tanh, 64, 64>;
    using Critic = ppo::Mlp<3, 1, ppo::Activation::Tanh, 64, 64>;
    static constexpr long long total_steps = 488 * 2048;
    static constexpr int eval_every_updates = 1;      // ours, as ppo_pendulum.cpp's: for --live-replay
    static constexpr int periodic_eval_episodes = 100;
    static constexpr int log_every_episodes = 100;
};
}  // namespace

int presets::pendulum_cleanrl(const ppo::Options& options) { return ppo::run<CleanRLPendulum>(options); }

// Registered, so that --load of a checkpoint this preset saved finds it by its sizes (tools/ppo_tools.hpp).
namespace {
const ppo::RegisterPreset registered_cleanrl{{"cleanrl", ppo::Pendulum::name, ppo::checkpoint_fits<ppo::ShapeOf<CleanRLPendulum>>, presets::pendulum_cleanrl,
                                   ppo::hyperparameters<CleanRLPendulum>}};
}  // namespace
