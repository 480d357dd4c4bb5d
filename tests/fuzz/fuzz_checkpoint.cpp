// A fuzz target for the checkpoint loader: any bytes at all, as a file, must be loaded or refused
// cleanly; no crash, no hang, no undefined behaviour, and a loaded agent must be usable (finite).
//
//   make fuzz                   libFuzzer (clang++), FUZZ_SECONDS per target, from the corpus below
//   build/fuzz_checkpoint DIR   replays every file in DIR (CTest does this with the corpus)
//
// The corpus (tests/fuzz/corpus/checkpoint/) holds real checkpoints of the sizes below (those of
// ppo_cartpole.cpp), so that mutations reach past the header into the checksum and shape checks.
#include "ppo.hpp"
#include "tests/config_agent.hpp"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>  // getpid (POSIX): a file of this process's own

namespace {

struct FuzzConfig : ppo::Defaults {  // ppo_cartpole.cpp's network sizes; the training constants do not matter here
    using Env = ppo::CartPole;
    using Policy = ppo::Categorical<2>;
    using Actor = ppo::Mlp<4, 2, ppo::Activation::Relu, 128>;
    using Critic = ppo::Mlp<4, 1, ppo::Activation::Relu, 128>;
};

const std::string& scratch_file() {
    static const std::string path =
        (std::filesystem::temp_directory_path() / ("ppo_fuzz_" + std::to_string(getpid()) + ".ckpt")).string();
    return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string& path = scratch_file();
    std::FILE* file = std::fopen(path.c_str(), "wb");
    if (!file) return 0;
    if (size > 0) std::fwrite(data, 1, size, file);
    std::fclose(file);
    auto agent = std::make_unique<ppo_test::Agent<FuzzConfig>>(1);
    const ppo::LoadResult result = ppo::load_agent(*agent, path);
    if (result.status == ppo::LoadStatus::Ok) {
        for (int i = 0; i < ppo_test::Agent<FuzzConfig>::Model::num_params; ++i)
            if (!std::isfinite(agent->model.params()[i])) std::abort();  // the loader must have refused it
        std::array<double, 1> action{};
        ppo::deterministic_action(agent->model, std::array<double, 4>{0.01, -0.02, 0.03, 0.0}.data(), action.data());
    } else if (result.message.empty()) {
        std::abort();  // a refusal must say why
    }
    std::remove(path.c_str());
    return 0;
}

#include "replay_main.hpp"  // without libFuzzer: a main() that replays files
