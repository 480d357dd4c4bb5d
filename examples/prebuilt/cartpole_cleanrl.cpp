// examples/prebuilt/cartpole_cleanrl.cpp: `./ppo_cartpole --preset cleanrl`, CleanRL's ppo.py.
//
// ppo::Defaults are ppo.py's defaults (written for CartPole-v1): 4 environments x 128 steps, 4
// epochs of 4 minibatches, gamma 0.99, lambda 0.95, clip 0.2, entropy 0.01, value 0.5 with the
// clipped value loss, gradients clipped to norm 0.5, one Adam at 2.5e-4 annealed (eps 1e-5),
// orthogonal init (gains sqrt(2), 0.01 for the actor, 1 for the critic), no target KL, no early
// stop. What the recipe adds: its networks, two hidden layers of 64 tanh units, and its budget.
// Where this is not exactly CleanRL:
//  - CleanRL runs total_timesteps // batch = 976 updates (499,712 steps); the budget here is that,
//    since the trainer rounds up to whole rollouts (500,000 would give 977).
//  - ppo.py uses gym's done, which is true at the 500-step time limit too: a truncated episode is
//    treated as terminated, with no bootstrap. Here it is bootstrapped from V(final observation)
//    (ppo.hpp section 6); there is no switch to do otherwise.
//  - CleanRL computes in float32; everything here is double. Its evaluation samples actions; this
//    program's takes the most likely one.
#include "ppo.hpp"
#include "examples/prebuilt/prebuilt.hpp"

namespace {
// (The hidden activation is a parameter only so that make bench can time the same recipe with
// relu, tests/bench_cartpole_64.cpp; the preset is tanh, CleanRL's.)
template <ppo::Activation Hidden = ppo::Activation::Tanh>
struct CleanRLCartPole : ppo::Defaults {
    using Env = ppo::CartPole;
    using Policy = ppo::Categorical<2>;
    using Actor = ppo::Mlp<4, 2, Hidden, 64, 64>;
    using Critic = ppo::Mlp<4, 1, Hidden, 64, 64>;
    static constexpr long long total_steps = 976 * 512;
};
}  // namespace

int presets::cartpole_cleanrl(const ppo::Options& options) { return ppo::run<CleanRLCartPole<>>(options); }

// Registered, so that --load of a checkpoint this preset saved finds it by its sizes (tools/ppo_tools.hpp).
namespace {
const ppo::RegisterPreset registered_cleanrl{{"cleanrl", ppo::CartPole::name, ppo::checkpoint_fits<ppo::ShapeOf<CleanRLCartPole<>>>, presets::cartpole_cleanrl,
                                   ppo::hyperparameters<CleanRLCartPole<>>}};
}  // namespace
