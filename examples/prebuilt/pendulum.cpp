// examples/prebuilt/pendulum.cpp: the trainer of the shape prebuilt::PendulumShape, compiled once (prebuilt.hpp).
#include "ppo.hpp"
#include "examples/prebuilt/prebuilt.hpp"

template int ppo::run_shape<prebuilt::PendulumShape, ppo::Outputs>(const ppo::Hyperparameters&, const ppo::Options&);
