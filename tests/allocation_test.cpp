// No heap allocation in the training loop: training for 20 rollouts allocates exactly as often as
// training for 2 (the curve's reservation at the start is all there is), counted by replacing the
// global operator new for this test binary.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "ppo.hpp"

namespace {
std::atomic<long long> allocations{0};
}

// g++ cannot see that this operator new takes its memory from malloc, and warns that the free()
// below mismatches it; here the two do match.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
    ++allocations;
    if (void* p = std::malloc(size ? size : 1)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
// The aligned forms (the tape's arrays and a layer's kept rows use them).
void* operator new[](std::size_t size, std::align_val_t alignment) {
    ++allocations;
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
struct Config {
    using Env = ppo::Pendulum;
    using Actor = ppo::Mlp<3, 1, Activation::Tanh, 16, 16>;
    using Critic = ppo::Mlp<3, 1, Activation::Tanh, 16>;
    using Model = ppo::ActorCritic<ppo::Gaussian<1>, Actor, Critic>;
    static constexpr bool scale_actions = true;
    static constexpr double initial_log_std = 0.0;
    static constexpr double actor_last_layer_scale = 1.0, critic_last_layer_scale = 1.0;
    static constexpr bool orthogonal_init = false;
    static constexpr long long total_steps = 1024;
    static constexpr int num_envs = 2, num_steps = 256;
    static constexpr double gamma = 0.9, gae_lambda = 0.95;
    static constexpr int update_epochs = 2, num_minibatches = 4;
    static constexpr double clip_range = 0.2, entropy_coef = 0.01, value_coef = 0.5;
    static constexpr bool clip_value_loss = true, normalize_advantages = true;
    static constexpr double max_grad_norm = 0.5;
    static constexpr double learning_rate_actor = 1e-3, learning_rate_critic = 3e-3;
    static constexpr bool anneal_lr = true;
    static constexpr double adam_eps = 1e-8, target_kl = 0.0;
    static constexpr bool normalize_observations = Normalize, normalize_rewards = Normalize;
    static constexpr double obs_clip = 10.0, reward_clip = 10.0;
    static constexpr bool early_stop = true;  // the periodic evaluations run too
    static constexpr int eval_every_updates = 1, periodic_eval_episodes = 2, log_every_episodes = 10;
};

// Allocations made by one call of train() for `rollouts` rollouts.
template <class C>
long long allocations_while_training(int rollouts) {
    auto agent = std::make_unique<ppo::Agent<C>>(7);
    auto trainer = std::make_unique<ppo::Trainer<C>>(*agent, 7);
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

TEST(NoAllocation, TheCounterSeesAllocations) {
    const long long before = allocations.load();
    auto p = std::make_unique<std::vector<double>>(100);
    EXPECT_GE(allocations.load() - before, 2);  // the vector object and its buffer
    const ppo::AlignedDoubles aligned(100);
    EXPECT_GE(allocations.load() - before, 3);  // and an aligned array
}

}  // namespace
