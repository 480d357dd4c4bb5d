// make bench's tanh-against-relu rows on CartPole: CleanRL's networks (two hidden layers of 64,
// `./ppo_cartpole --preset cleanrl`) with tanh, and the same with relu, every other constant the
// preset's (examples/prebuilt/cartpole_cleanrl.cpp). Only the activation differs, so the two
// rows compare the cost of tanh with that of relu at the same arithmetic in the layers.
// usage: build/bench_cartpole_64 --preset tanh|relu [the programs' flags]
#include "ppo.hpp"
#define PPO_TOOLS_IMPLEMENTATION  // a program of one file: the tools' plain functions here
#include "tools/ppo_tools.hpp"
#include "examples/prebuilt/cartpole_cleanrl.cpp"  // the recipe itself, CleanRLCartPole<Hidden>, not a copy

int main(int argc, char** argv) {
    const ppo::Options options = ppo::parse_options(argc, argv, {"tanh", "relu"});
    if (options.preset == "relu") return ppo::run<CleanRLCartPole<ppo::Activation::Relu>>(options);
    if (options.preset == "tanh" || options.help) return ppo::run<CleanRLCartPole<ppo::Activation::Tanh>>(options);
    std::fprintf(stderr, "%s: say --preset tanh or --preset relu\n", argv[0]);
    return 2;
}
