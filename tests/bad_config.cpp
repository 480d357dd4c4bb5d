// Configurations that cannot work must not compile, and the compiler must say why. CTest compiles
// this file once per case (BAD_CASE = 1, 2, ...) and requires the static_assert's message.
#include "ppo.hpp"

struct Base : ppo::Defaults {
    using Env = ppo::CartPole;
    using Actor = ppo::Mlp<4, 2, ppo::Activation::Relu, 8>;
    using Critic = ppo::Mlp<4, 1, ppo::Activation::Relu, 8>;
    using Policy = ppo::Categorical<2>;
    static constexpr long long total_steps = 1000;
    static constexpr int num_envs = 2, num_steps = 16;
    static constexpr int update_epochs = 1, num_minibatches = 2;
    static constexpr double entropy_coef = 0.0;
    static constexpr bool clip_value_loss = false;
    static constexpr double max_grad_norm = 0.0, learning_rate_actor = 1e-3, learning_rate_critic = 1e-3;
    static constexpr bool anneal_lr = false;
    static constexpr double adam_eps = 1e-8;
    static constexpr double actor_last_layer_scale = 1.0;
    static constexpr bool orthogonal_init = false;
    static constexpr int eval_every_updates = 1, periodic_eval_episodes = 1, log_every_episodes = 10;
};

// A small environment that keeps the contract, but for the one member that cases 10 to 17 each
// leave out or get wrong.
struct Toy {
#if BAD_CASE != 10
    static constexpr const char* name = "Toy";
#endif
#if BAD_CASE != 11
    static constexpr int obs_dim = 4;
#endif
#if BAD_CASE != 12
    static constexpr int num_actions = 2;
#else
    static constexpr int num_actions = 3;  // the policy below is Categorical<2>
#endif
#if BAD_CASE != 13
    static constexpr int max_episode_steps = 10;
#endif
#if BAD_CASE != 14
    static constexpr double solved_return = 5.0;
#else
    static constexpr int solved_return = 5;  // mistyped: an int
#endif
#if BAD_CASE != 15
    std::array<double, 4> reset(std::uint64_t) { return {}; }
#endif
    std::array<double, 4> reset() { return {}; }
#if BAD_CASE != 16
    ppo::StepResult<4> step(const double*) { return {{}, 1.0, false, false}; }
#else
    ppo::StepResult<3> step(const double*) { return {{}, 1.0, false, false}; }  // the wrong observation size
#endif
#if BAD_CASE != 17
    std::string render() const { return ""; }
#endif
};

// A continuous toy without its action bounds (case 18) or with them reversed (case 19).
struct ToyContinuous {
    static constexpr const char* name = "ToyContinuous";
    static constexpr int obs_dim = 4, action_dim = 1, max_episode_steps = 10;
    static constexpr double solved_return = 5.0;
#if BAD_CASE == 19
    static constexpr double action_low = 1.0, action_high = -1.0;
#elif BAD_CASE != 18
    static constexpr double action_low = -1.0, action_high = 1.0;
#endif
    std::array<double, 4> reset(std::uint64_t) { return {}; }
    std::array<double, 4> reset() { return {}; }
    ppo::StepResult<4> step(const double*) { return {{}, 1.0, false, false}; }
    std::string render() const { return ""; }
};

#if BAD_CASE == 1
struct Bad : Base { static constexpr int num_minibatches = 3; };  // 32 samples in 3 minibatches
#elif BAD_CASE == 2
struct Bad : Base { static constexpr double clip_range = 1.5; };
#elif BAD_CASE == 3
struct Bad : Base {  // the actor reads 3 numbers, CartPole gives 4
    using Actor = ppo::Mlp<3, 2, ppo::Activation::Relu, 8>;
    using Critic = ppo::Mlp<3, 1, ppo::Activation::Relu, 8>;
};
#elif BAD_CASE == 4
struct Bad : Base { static constexpr int num_minibatches = 0; };
#elif BAD_CASE == 5
struct Bad : Base { static constexpr int eval_every_updates = 0; };  // was a division by zero at run time
#elif BAD_CASE == 6
struct Bad : Base { static constexpr int periodic_eval_episodes = 0; };  // was "mean return nan"
#elif BAD_CASE == 7
struct Bad : Base { static constexpr double obs_clip = -1.0; };  // was silent garbage
#elif BAD_CASE == 8
struct Bad : Base { static constexpr long long total_steps = 1LL << 62; };  // was an overflow
#elif BAD_CASE == 9
struct Bad : Base { static constexpr int num_steps = 1 << 22; };  // was bad_alloc
#elif BAD_CASE >= 10 && BAD_CASE <= 17
struct Bad : Base { using Env = Toy; };
#elif BAD_CASE == 18 || BAD_CASE == 19
struct Bad : Base {
    using Env = ToyContinuous;
    using Actor = ppo::Mlp<4, 1, ppo::Activation::Relu, 8>;
    using Policy = ppo::Gaussian<1>;
    static constexpr double initial_log_std = 0.0;
    static constexpr bool scale_actions = false;
};
#elif BAD_CASE == 20
struct Bad : Base {  // names a Model of its own, which could disagree with Actor and Critic
    using Actor = ppo::Mlp<4, 2, ppo::Activation::Tanh, 64, 64>;
    using Model = ppo::ActorCritic<ppo::Categorical<2>, ppo::Mlp<4, 2, ppo::Activation::Relu, 8>, Critic>;
};
#elif BAD_CASE == 21
struct Bad : Base { static constexpr double initial_log_std = 0.5; };  // a Gaussian's constant, on a categorical policy
#elif BAD_CASE == 22
struct Bad : Base {  // a Gaussian policy on the categorical defaults: no initial_log_std, no scale_actions
    using Env = ToyContinuous;
    using Actor = ppo::Mlp<4, 1, ppo::Activation::Relu, 8>;
    using Policy = ppo::Gaussian<1>;
};
#elif BAD_CASE == 23
struct Bad : ppo::Defaults {  // no Policy
    using Env = ppo::CartPole;
    using Actor = ppo::Mlp<4, 2, ppo::Activation::Relu, 8>;
    using Critic = ppo::Mlp<4, 1, ppo::Activation::Relu, 8>;
};
#endif

int main() { return ppo::run<Bad>(ppo::RunOptions{}); }
