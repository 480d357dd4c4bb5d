// environments_test.cpp: the environments (ppo.hpp section 11, examples/acrobot.hpp), where the
// reference trajectories do not reach.
//
// CartPole-v1's, Pendulum-v1's and Acrobot-v1's physics are checked step by step against
// Gymnasium's own trajectories in vectors_test.cpp (tests/vectors/*.traj).
//
// Acrobot-v1: what its reference trajectories (tests/vectors/acrobot_*.traj) do not reach. None of
// the four crosses theta = +-pi or comes near a speed bound, so the wrap and the bound are checked
// here against Gymnasium's own rules, from states chosen to need them; and the reset, the
// observation and the drawing.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "ppo.hpp"
#include "examples/acrobot.hpp"

namespace {

using ppo::Acrobot;

bool is_float32(double x) { return double(float(x)) == x; }

// Gymnasium's wrap(x, -pi, pi), as acrobot.py writes it.
double gymnasium_wrap(double x) {
    const double diff = ppo::pi - -ppo::pi;
    while (x > ppo::pi) x = x - diff;
    while (x < -ppo::pi) x = x + diff;
    return x;
}

// Both links swinging fast past the top: the angles leave [-pi, pi] during the step and must come
// back by a whole turn, the angles' own numbers changing by 2 pi (not left at 3.3 or -3.3).
TEST(Acrobot, AnglesPastPiAreWrappedByAWholeTurn) {
    for (const double direction : {+1.0, -1.0}) {
        const std::array<double, 4> start{direction * 3.1, direction * 3.1, direction * 2.0, direction * 2.0};
        const std::array<double, 4> raw = Acrobot::rk4(start, 0.0);
        ASSERT_GT(std::abs(raw[0]), ppo::pi) << "the start must swing theta1 past pi for this test to mean anything";
        ASSERT_GT(std::abs(raw[1]), ppo::pi);
        Acrobot env;
        env.set_state(start.data());
        const double idle = 1;  // torque 0
        env.step(&idle);
        for (int i = 0; i < 2; ++i) {
            EXPECT_EQ(env.state[std::size_t(i)], gymnasium_wrap(raw[std::size_t(i)])) << "angle " << i;
            EXPECT_GE(env.state[std::size_t(i)], -ppo::pi);
            EXPECT_LE(env.state[std::size_t(i)], ppo::pi);
        }
        EXPECT_EQ(env.state[2], raw[2]);  // the speeds are not wrapped
    }
}

// Speeds past 4 pi and 9 pi are cut to exactly the bound on their side, each speed to its own.
TEST(Acrobot, SpeedsAreBoundedAtFourPiAndNinePi) {
    for (const double direction : {+1.0, -1.0}) {
        const std::array<double, 4> start{0.0, 0.0, direction * 20.0, direction * 40.0};
        const std::array<double, 4> raw = Acrobot::rk4(start, 0.0);
        ASSERT_GT(std::abs(raw[2]), Acrobot::max_vel_1);
        ASSERT_GT(std::abs(raw[3]), Acrobot::max_vel_2);
        Acrobot env;
        env.set_state(start.data());
        const double idle = 1;
        env.step(&idle);
        EXPECT_EQ(env.state[2], std::copysign(4 * ppo::pi, raw[2]));
        EXPECT_EQ(env.state[3], std::copysign(9 * ppo::pi, raw[3]));
    }
}

// The three actions are the torques -1, 0, +1: pushing the second link's joint one way or the
// other from rest turns the links in opposite directions, and action 1 leaves the links at rest
// at the bottom (to 1e-15: Gymnasium's cos(theta1 - pi/2) at theta1 = 0 is 6e-17, not 0).
TEST(Acrobot, ActionsAreTheThreeTorques) {
    const std::array<double, 4> rest{};
    for (int a = 0; a < Acrobot::num_actions; ++a) {
        Acrobot env;
        env.set_state(rest.data());
        const double action = a;
        const ppo::StepResult<6> step = env.step(&action);
        EXPECT_EQ(step.reward, -1.0);
        EXPECT_FALSE(step.terminated);
        if (a == 1) { for (double s : env.state) EXPECT_LT(std::abs(s), 1e-15); }
        else EXPECT_EQ(env.state[3] > 0, a == 2) << "action " << a;  // the torque's sign turns theta2
    }
}

TEST(Acrobot, ResetIsSeededSmallAndFloat32) {
    Acrobot a, b;
    const std::array<double, 6> first = a.reset(7);
    b.reset(7);
    EXPECT_EQ(a.state, b.state);
    for (double s : a.state) {
        EXPECT_GE(s, -0.1);
        EXPECT_LE(s, 0.1);
        EXPECT_TRUE(is_float32(s)) << s << ": Gymnasium stores the reset state as float32";
    }
    const std::array<double, 6> expected{std::cos(a.state[0]), std::sin(a.state[0]), std::cos(a.state[1]),
                                         std::sin(a.state[1]), a.state[2], a.state[3]};
    for (int i = 0; i < 6; ++i) {
        EXPECT_TRUE(is_float32(first[std::size_t(i)]));
        EXPECT_NEAR(first[std::size_t(i)], expected[std::size_t(i)], 1e-7) << "observation " << i;
    }
    EXPECT_EQ(a.elapsed_steps, 0);
    a.reset();  // the next episode continues the seeded stream
    EXPECT_NE(a.state, b.state);
}

TEST(Acrobot, RenderShowsBothLinksAndTheBar) {
    Acrobot env;
    const std::array<double, 4> hanging{};
    env.set_state(hanging.data());
    const std::string down = env.render();
    // Hanging straight down: the free end 'O' is below the pivot '+', the bar above it.
    ASSERT_NE(down.find('+'), std::string::npos);
    ASSERT_NE(down.find('O'), std::string::npos);
    ASSERT_NE(down.find('o'), std::string::npos);
    ASSERT_NE(down.find("-----"), std::string::npos);
    EXPECT_LT(down.find("-----"), down.find('+'));
    EXPECT_LT(down.find('+'), down.find('O'));
    EXPECT_NE(down.find("free end -2.00"), std::string::npos) << down;
    // Both links straight up: the free end is drawn above the bar.
    const std::array<double, 4> up{ppo::pi, 0.0, 0.0, 0.0};
    env.set_state(up.data());
    const std::string top = env.render();
    EXPECT_LT(top.find('O'), top.find("-----")) << top;
}

}  // namespace
