// examples/prebuilt/acrobot.cpp: the trainer of the shape prebuilt::AcrobotShape, compiled once (prebuilt.hpp).
#include "ppo.hpp"
#include "examples/acrobot.hpp"
#include "examples/prebuilt/prebuilt.hpp"

template int ppo::run_shape<prebuilt::AcrobotShape, ppo::Outputs>(const ppo::Hyperparameters&, const ppo::Options&);
