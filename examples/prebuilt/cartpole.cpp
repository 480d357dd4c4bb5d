// examples/prebuilt/cartpole.cpp: the trainer of the shape prebuilt::CartPoleShape, compiled once (prebuilt.hpp).
#include "ppo.hpp"
#include "examples/prebuilt/prebuilt.hpp"

template int ppo::run_shape<prebuilt::CartPoleShape, ppo::Outputs>(const ppo::Hyperparameters&, const ppo::Options&);
