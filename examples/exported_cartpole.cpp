// examples/exported_cartpole.cpp: a trained policy taken away. `./ppo_cartpole --export PATH`
// writes the trained actor as one C header (tools/ppo_tools.hpp section 2.3); this program drives
// CartPole-v1 with it and nothing of the trainer: the physics (ppo::CartPole, ppo.hpp section 11)
// and ppo_policy_act. Tutorial chapter 4 runs it:
//   make exported-cartpole   (./ppo_cartpole --seed 1 --export build/cartpole_policy.h, then this)
// The actions are the trained agent's, bit for bit (tests/export_test.cpp), so these episodes are
// the ones the agent would play from the same starts.
#include <cstdio>

#include "ppo.hpp"             // for ppo::CartPole alone
#include "cartpole_policy.h"   // the exported actor (build/, made by make exported-cartpole)

int main() {
    static_assert(PPO_POLICY_OBS_DIM == ppo::CartPole::obs_dim && PPO_POLICY_DISCRETE == 1, "a CartPole policy");
    double total_return = 0;
    for (int episode = 0; episode < 5; ++episode) {
        ppo::CartPole env;
        std::array<double, 4> observation = env.reset(std::uint64_t(100 + episode));
        double episode_return = 0;
        int steps = 0;
        for (;;) {
            double action[PPO_POLICY_ACTION_SIZE];
            ppo_policy_act(observation.data(), action);  // action[0]: 0 pushes left, 1 right
            const ppo::StepResult<4> step = env.step(action);
            episode_return += step.reward;
            ++steps;
            observation = step.observation;
            if (step.terminated || step.truncated) break;
        }
        std::printf("episode %d (reset seed %d): %d steps, return %.0f\n", episode + 1, 100 + episode, steps, episode_return);
        total_return += episode_return;
    }
    std::printf("mean return %.1f over 5 episodes\n", total_return / 5);
}
