// tests/config_agent.hpp: the agent and the trainer of a configuration, as the tests make them.
// ppo.hpp's are of a shape (ppo::ShapeOf<Config>), made from the configuration's hyperparameters
// (ppo::hyperparameters<Config>(), which checks them); these two say it once.
#ifndef PPO_TESTS_CONFIG_AGENT_HPP
#define PPO_TESTS_CONFIG_AGENT_HPP

#include <cstdint>

#include "ppo.hpp"

namespace ppo_test {
template <class Config>
struct Agent : ppo::Agent<ppo::ShapeOf<Config>> {
    using Base = ppo::Agent<ppo::ShapeOf<Config>>;
    Agent() : Base(ppo::hyperparameters<Config>()) {}  // the weights at 0
    explicit Agent(std::uint64_t seed) : Base(ppo::hyperparameters<Config>(), seed) {}
};
template <class Config>
using Trainer = ppo::Trainer<ppo::ShapeOf<Config>>;
}  // namespace ppo_test

#endif  // PPO_TESTS_CONFIG_AGENT_HPP
