// A fuzz target for the checkpoint loader: any bytes at all, as a file, must be loaded or refused
// cleanly; no crash, no hang, no undefined behaviour, and a loaded agent must be usable (finite).
//
//   make fuzz                   libFuzzer (clang++), FUZZ_SECONDS per target, from the corpus below
//   build/fuzz_checkpoint DIR   replays every file in DIR (CTest does this with the corpus)
//
// The corpus (tests/fuzz/corpus/checkpoint/) holds real checkpoints of the sizes below (those of
// ppo_cartpole.cpp), so that mutations reach past the header into the checksum and shape checks.
#include "ppo.hpp"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>  // getpid (POSIX): a file of this process's own

namespace {

struct FuzzConfig {  // ppo_cartpole.cpp's network sizes; the training constants do not matter here
    using Env = ppo::CartPole;
    using Actor = ppo::Mlp<4, 2, ppo::Activation::Relu, 128>;
    using Critic = ppo::Mlp<4, 1, ppo::Activation::Relu, 128>;
    using Model = ppo::ActorCritic<ppo::Categorical<2>, Actor, Critic>;
    static constexpr long long total_steps = 512;
    static constexpr int num_envs = 4, num_steps = 128;
    static constexpr double gamma = 0.99, gae_lambda = 0.95;
    static constexpr int update_epochs = 1, num_minibatches = 4;
    static constexpr double clip_range = 0.2, entropy_coef = 0.0, value_coef = 0.5;
    static constexpr bool clip_value_loss = false, normalize_advantages = true;
    static constexpr bool advantage_std_unbiased = true, bootstrap_truncated = true;
    static constexpr double max_grad_norm = 0.0, learning_rate_actor = 1e-3, learning_rate_critic = 1e-3;
    static constexpr bool anneal_lr = false;
    static constexpr double adam_eps = 1e-8, target_kl = 0.0;
    static constexpr double adam_eps_sqrt = 0.0;
    static constexpr int obs_stats_warmup_rollouts = 0;
    static constexpr double actor_last_layer_scale = 1.0, critic_last_layer_scale = 1.0, initial_log_std = 0.0;
    static constexpr bool orthogonal_init = false;
    static constexpr bool scale_actions = false, normalize_observations = false, normalize_rewards = false;
    static constexpr double obs_clip = 10.0, reward_clip = 10.0;
    static constexpr bool early_stop = false;
    static constexpr int eval_every_updates = 1, periodic_eval_episodes = 1, log_every_episodes = 10;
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
    auto agent = std::make_unique<ppo::Agent<FuzzConfig>>(1);
    const ppo::LoadResult result = ppo::load_agent(*agent, path);
    if (result.status == ppo::LoadStatus::Ok) {
        for (int i = 0; i < FuzzConfig::Model::num_params; ++i)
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
