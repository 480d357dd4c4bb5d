// make bench's tanh-against-relu rows on CartPole: CleanRL's networks (two hidden layers of 64,
// `./ppo_cartpole --preset cleanrl`) with tanh, and the same with relu, every other constant the
// preset's (examples/prebuilt/cartpole_cleanrl.cpp). Only the activation differs, so the two
// rows compare the cost of tanh with that of relu at the same arithmetic in the layers.
// usage: build/bench_cartpole_64 --preset tanh|relu [the programs' flags]
#include "ppo.hpp"

namespace {
template <ppo::Activation Hidden>
struct CleanRLCartPoleNetworks : ppo::Defaults {
    using Env = ppo::CartPole;
    using Policy = ppo::Categorical<2>;
    using Actor = ppo::Mlp<4, 2, Hidden, 64, 64>;
    using Critic = ppo::Mlp<4, 1, Hidden, 64, 64>;
    static constexpr long long total_steps = 976 * 512;
};
}  // namespace

int main(int argc, char** argv) {
    const ppo::Options options = ppo::parse_options(argc, argv, {"tanh", "relu"});
    if (options.preset == "relu") return ppo::run<CleanRLCartPoleNetworks<ppo::Activation::Relu>>(options);
    if (options.preset == "tanh" || options.help) return ppo::run<CleanRLCartPoleNetworks<ppo::Activation::Tanh>>(options);
    std::fprintf(stderr, "%s: say --preset tanh or --preset relu\n", argv[0]);
    return 2;
}
