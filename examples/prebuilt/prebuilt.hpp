// examples/prebuilt/prebuilt.hpp: what the Makefile compiles once, so that changing a constant of
// a program recompiles only that program's own file.
//
// The trainer is compiled for a shape, ppo::Shape: the networks, the environment and the size of
// the rollout (ppo.hpp section 13). The rest of a configuration, every other constant, is a value
// that the trainer reads at run time. So the trainer of each program's shape is compiled once,
// here, and serves the program's configuration whatever its constants say. The `extern template`
// lines tell the compiler that these trainers exist elsewhere: a program whose shape is one of
// them compiles none of the trainer. Change a program's networks or its rollout's size and its
// shape is a new one, which the program's own file then compiles (a few seconds more, the same
// numbers).
//
// The presets are here too, each in its own file: a preset is a recipe of someone else's
// (CleanRL's, RLtools'), a configuration that derives from ppo::Defaults or ppo::ContinuousDefaults
// (fixed) and never from a program's own, so that editing ppo_cartpole.cpp or ppo_pendulum.cpp
// leaves every preset as it was, to the last bit (tests/presets_test.sh shows it).
#ifndef PPO_PREBUILT_HPP
#define PPO_PREBUILT_HPP

#include "ppo.hpp"
#include "examples/acrobot.hpp"  // ppo::Acrobot, AcrobotShape's environment
#include "tools/ppo_tools.hpp"

namespace prebuilt {
using ppo::Activation;
// ppo_cartpole.cpp's networks, 4 environments x 128 steps (cartpole.cpp)
using CartPoleShape = ppo::Shape<ppo::ActorCritic<ppo::Categorical<2>, ppo::Mlp<4, 2, Activation::Relu, 128>,
                                                  ppo::Mlp<4, 1, Activation::Relu, 128>>, ppo::CartPole, 4, 128>;
// ppo_pendulum.cpp's and the rltools preset's, 4 x 1024 (pendulum.cpp)
using PendulumShape = ppo::Shape<ppo::ActorCritic<ppo::Gaussian<1>, ppo::Mlp<3, 1, Activation::Relu, 64, 64>,
                                                  ppo::Mlp<3, 1, Activation::Relu, 64, 64>>, ppo::Pendulum, 4, 1024>;
// examples/ppo_acrobot.cpp's, 4 x 128 (acrobot.cpp)
using AcrobotShape = ppo::Shape<ppo::ActorCritic<ppo::Categorical<3>, ppo::Mlp<6, 3, Activation::Relu, 128>,
                                                 ppo::Mlp<6, 1, Activation::Relu, 128>>, ppo::Acrobot, 4, 128>;
}  // namespace prebuilt

extern template int ppo::run_shape<prebuilt::CartPoleShape, ppo::Outputs>(const ppo::Hyperparameters&, const ppo::Options&);
extern template int ppo::run_shape<prebuilt::PendulumShape, ppo::Outputs>(const ppo::Hyperparameters&, const ppo::Options&);
extern template int ppo::run_shape<prebuilt::AcrobotShape, ppo::Outputs>(const ppo::Hyperparameters&, const ppo::Options&);

namespace presets {
int cartpole_cleanrl(const ppo::Options& options);       // cartpole_cleanrl.cpp: CleanRL's ppo.py
int pendulum_rltools(const ppo::Options& options);       // pendulum_rltools.cpp: RLtools' PPO Pendulum example
int pendulum_rltools_tanh(const ppo::Options& options);  // the same with tanh hidden layers
int pendulum_cleanrl(const ppo::Options& options);       // pendulum_cleanrl.cpp: CleanRL's ppo_continuous_action.py
}  // namespace presets

#endif  // PPO_PREBUILT_HPP
