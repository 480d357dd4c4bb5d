// No heap allocation in the training loop: training for 20 rollouts allocates exactly as often as
// training for 2 (the curve's reservation at the start is all there is), counted by replacing the
// global operator new for this test binary.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <cstdlib>
#include <new>

#include <unistd.h>  // getpid (POSIX): a file name of this process's own

#include "ppo.hpp"
#include "config_agent.hpp"

namespace {
std::atomic<long long> allocations{0};
std::atomic<std::size_t> largest_allocation{0};  // the largest single request since the last reset
void note(std::size_t size) {
    ++allocations;
    if (size > largest_allocation.load()) largest_allocation = size;
}
}

// g++ cannot see that this operator new takes its memory from malloc, and warns that the free()
// below mismatches it; here the two do match.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
    note(size);
    if (void* p = std::malloc(size ? size : 1)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
// The nothrow form too (std::stable_sort's buffer uses it): left to the library, its memory would
// come from the library's operator new and be given back to the free() above, which a sanitizer
// build reports as a mismatch.
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
    note(size);
    return std::malloc(size ? size : 1);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
// The aligned forms (the tape's arrays and a layer's kept rows use them).
void* operator new[](std::size_t size, std::align_val_t alignment) {
    note(size);
    const std::size_t a = static_cast<std::size_t>(alignment);
    if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
    throw std::bad_alloc();
}
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace {

using ppo::Activation;

template <bool Normalize>
struct Config : ppo::ContinuousDefaults {
    using Env = ppo::Pendulum;
    using Actor = ppo::Mlp<3, 1, Activation::Tanh, 16, 16>;
    using Critic = ppo::Mlp<3, 1, Activation::Tanh, 16>;
    using Policy = ppo::Gaussian<1>;
    static constexpr bool scale_actions = true;
    static constexpr double actor_last_layer_scale = 1.0;
    static constexpr bool orthogonal_init = false;
    static constexpr long long total_steps = 1024;
    static constexpr int num_envs = 2, num_steps = 256;
    static constexpr double gamma = 0.9;
    static constexpr int update_epochs = 2, num_minibatches = 4;
    static constexpr double entropy_coef = 0.01;
    static constexpr double learning_rate_actor = 1e-3, learning_rate_critic = 3e-3;
    static constexpr double adam_eps = 1e-8;
    static constexpr bool normalize_observations = Normalize, normalize_rewards = Normalize;
    static constexpr bool early_stop = true;  // the periodic evaluations run too
    static constexpr int eval_every_updates = 1, periodic_eval_episodes = 2, log_every_episodes = 10;
};

// Allocations made by one call of train() for `rollouts` rollouts.
template <class C>
long long allocations_while_training(int rollouts) {
    auto agent = std::make_unique<ppo_test::Agent<C>>(7);
    auto trainer = std::make_unique<ppo_test::Trainer<C>>(*agent, 7);
    ppo::TrainOptions options;
    options.seed = 7;
    options.total_steps = (long long)rollouts * C::num_envs * C::num_steps;
    options.early_stop = true;  // Pendulum never gets past -200 this soon: every evaluation runs
    options.quiet = true;
    const long long before = allocations.load();
    const ppo::TrainResult result = trainer->train(options);
    const long long made = allocations.load() - before;
    EXPECT_EQ(result.updates, rollouts);
    EXPECT_EQ(int(result.evaluations.size()), rollouts);
    return made;
}

TEST(NoAllocation, TrainingAllocatesTheSameForTwoOrTwentyRollouts) {
    const long long two = allocations_while_training<Config<false>>(2);
    const long long twenty = allocations_while_training<Config<false>>(20);
    EXPECT_EQ(twenty, two) << "allocations that grow with the number of rollouts";
    EXPECT_LE(two, 4) << "train() should only reserve its result's curves";
}

TEST(NoAllocation, AlsoWithNormalization) {
    EXPECT_EQ(allocations_while_training<Config<true>>(20), allocations_while_training<Config<true>>(2));
}

// The loader never holds more than a checkpoint of this build: a 256 MiB file (sparse: it takes
// no disk) that begins with a real checkpoint is refused from its first bytes.
TEST(NoAllocation, LoadingAHugeFileAllocatesNoMoreThanOneCheckpoint) {
    using C = Config<false>;
    using Model = ppo_test::Agent<C>::Model;
    const std::string path = (std::filesystem::path(testing::TempDir()) / ("ppo_huge_" + std::to_string(::getpid()) + ".ckpt")).string();
    auto agent = std::make_unique<ppo_test::Agent<C>>(3);
    ASSERT_EQ(ppo::save_agent(*agent, path), "");
    const std::size_t checkpoint_bytes = std::size_t(std::filesystem::file_size(path));
    ASSERT_LT(checkpoint_bytes, std::size_t(8 * (Model::num_params + 64)));
    std::filesystem::resize_file(path, std::uintmax_t(1) << 28);
    largest_allocation = 0;
    const ppo::LoadResult result = ppo::load_agent(*agent, path);
    EXPECT_EQ(int(result.status), int(ppo::LoadStatus::Corrupted)) << result.message;
    EXPECT_NE(result.message.find("bytes too many"), std::string::npos) << result.message;
    EXPECT_LE(largest_allocation.load(), checkpoint_bytes + 1) << "the loader read more than one checkpoint's bytes";
    std::filesystem::remove(path);
}

TEST(NoAllocation, TheCounterSeesAllocations) {
    const long long before = allocations.load();
    auto p = std::make_unique<std::vector<double>>(100);
    EXPECT_GE(allocations.load() - before, 2);  // the vector object and its buffer
    const ppo::AlignedDoubles aligned(100);
    EXPECT_GE(allocations.load() - before, 3);  // and an aligned array
}

}  // namespace
