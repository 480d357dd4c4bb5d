// examples/acrobot.hpp: Acrobot-v1, an environment in a header of its own, beside ppo.hpp.
//
// ppo.hpp carries CartPole and Pendulum (section 11). Another task is a header like this one: a
// struct with the members that ppo.hpp's Use block lists, which appendix G's contract::Check checks
// member by member when a configuration names it (`using Env = ppo::Acrobot;`). ppo.hpp's code
// never uses this file; a program that trains on Acrobot includes it. Tutorial chapter 9 writes it
// from Gymnasium's acrobot.py and checks it against Gymnasium's trajectories (tests/vectors/).
// It is in namespace ppo only so that the programs and tests can call it ppo::Acrobot, beside
// ppo::CartPole; an environment of yours can live in any namespace.
#ifndef PPO_EXAMPLES_ACROBOT_HPP
#define PPO_EXAMPLES_ACROBOT_HPP

#include "ppo.hpp"

namespace ppo {

// Acrobot-v1 (Gymnasium's acrobot.py, after Sutton and Barto): two links hang from a fixed pivot,
// with a motor only at the joint between them. The task is to swing the free end above a bar one
// link's length above the pivot, in as few steps as possible. The motor is too weak to lift the
// links straight up: the agent must pump energy in, swing by swing.
struct Acrobot {
    static constexpr const char* name = "Acrobot-v1";
    static constexpr int obs_dim = 6;
    static constexpr int num_actions = 3;  // discrete: torque -1, 0 or +1 on the joint
    static constexpr int max_episode_steps = 500;
    static constexpr double solved_return = -100.0;  // Gymnasium's reward_threshold
    static constexpr double dt = 0.2;                // seconds between steps: one rk4 step of 0.2 s
    static constexpr double link_length_1 = 1.0;     // (the second link's length matters only to drawing)
    static constexpr double link_mass_1 = 1.0, link_mass_2 = 1.0;
    static constexpr double link_com_pos_1 = 0.5, link_com_pos_2 = 0.5;  // centres of mass
    static constexpr double link_moi = 1.0;                              // moment of inertia of each
    static constexpr double g = 9.8;
    static constexpr double max_vel_1 = 4 * pi, max_vel_2 = 9 * pi;
    static constexpr std::array<double, 3> avail_torque{-1.0, 0.0, +1.0};

    // theta1 (0: the first link points down), theta2 (the second link's angle relative to the
    // first), and their speeds.
    std::array<double, 4> state{};
    int elapsed_steps = 0;
    Rng rng{0};

    // The angles go in as cosine and sine: an angle's number jumps from pi to -pi where the link
    // does not move at all, its cosine and sine do not.
    std::array<double, 6> observation() const {
        return {to_float32(portable::cos(state[0])), to_float32(portable::sin(state[0])),
                to_float32(portable::cos(state[1])), to_float32(portable::sin(state[1])),
                to_float32(state[2]), to_float32(state[3])};
    }
    void set_state(const double* s) { std::copy(s, s + 4, state.begin()); }

    // Gymnasium draws the four uniformly in [-0.1, 0.1] (both links nearly hanging down, nearly
    // still) and stores them as float32 (reset's .astype(np.float32)); every later state is
    // float64, as rk4 returns it.
    std::array<double, 6> reset(std::uint64_t seed) { rng = Rng(seed); return reset(); }
    std::array<double, 6> reset() {
        for (double& s : state) s = to_float32(rng.uniform(-0.1, 0.1));
        elapsed_steps = 0;
        return observation();
    }

    // Gymnasium's _dsdt with its default "book" dynamics (Sutton and Barto's equations; the NIPS
    // paper's version misses a term): the rates of change of the state under joint torque `a`.
    // Written in Python's order of operations, so each rounding is the one numpy makes.
    static std::array<double, 4> dsdt(const std::array<double, 4>& s, double a) {
        constexpr double m1 = link_mass_1, m2 = link_mass_2, l1 = link_length_1;
        constexpr double lc1 = link_com_pos_1, lc2 = link_com_pos_2, I1 = link_moi, I2 = link_moi;
        const double theta1 = s[0], theta2 = s[1], dtheta1 = s[2], dtheta2 = s[3];
        const double d1 = m1 * (lc1 * lc1) + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * portable::cos(theta2)) + I1 + I2;
        const double d2 = m2 * (lc2 * lc2 + l1 * lc2 * portable::cos(theta2)) + I2;
        const double phi2 = m2 * lc2 * g * portable::cos(theta1 + theta2 - pi / 2.0);
        const double phi1 = -m2 * l1 * lc2 * (dtheta2 * dtheta2) * portable::sin(theta2) -
                            2 * m2 * l1 * lc2 * dtheta2 * dtheta1 * portable::sin(theta2) +
                            (m1 * lc1 + m2 * l1) * g * portable::cos(theta1 - pi / 2) + phi2;
        const double ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * (dtheta1 * dtheta1) * portable::sin(theta2) - phi2) /
                                (m2 * (lc2 * lc2) + I2 - (d2 * d2) / d1);
        const double ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
        return {dtheta1, dtheta2, ddtheta1, ddtheta2};
    }

    // Gymnasium's rk4 over t = [0, dt], keeping only the last value: one classical fourth-order
    // Runge-Kutta step. (Gymnasium carries the torque as a fifth state variable whose rate is 0;
    // here it is an argument, the same numbers.)
    static std::array<double, 4> rk4(const std::array<double, 4>& y0, double a) {
        constexpr double dt2 = dt / 2.0;
        auto along = [&](const std::array<double, 4>& k, double h) {  // y0 + h * k
            return std::array<double, 4>{y0[0] + h * k[0], y0[1] + h * k[1], y0[2] + h * k[2], y0[3] + h * k[3]};
        };
        const std::array<double, 4> k1 = dsdt(y0, a);
        const std::array<double, 4> k2 = dsdt(along(k1, dt2), a);
        const std::array<double, 4> k3 = dsdt(along(k2, dt2), a);
        const std::array<double, 4> k4 = dsdt(along(k3, dt), a);
        std::array<double, 4> y{};
        for (int i = 0; i < 4; ++i) y[i] = y0[i] + dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        return y;
    }

    // Gymnasium's wrap: an angle is taken back into [m, M] by subtracting or adding whole turns
    // (not by a modulo, as Pendulum's angle_normalize does: the roundings would differ).
    static double wrap(double x, double m, double M) {
        const double diff = M - m;
        while (x > M) x = x - diff;
        while (x < m) x = x + diff;
        return x;
    }
    // Gymnasium's bound: a speed is cut to [m, M].
    static double bound(double x, double m, double M) { return std::min(std::max(x, m), M); }

    // The free end's height above the pivot is -cos th1 - cos(th1 + th2), in link lengths.
    bool free_end_above_bar() const { return -portable::cos(state[0]) - portable::cos(state[1] + state[0]) > 1.0; }

    // `action` is 0, 1 or 2: the index into avail_torque (Gymnasium's torque noise is 0 by default).
    StepResult<6> step(const double* action) {
        const int a = std::clamp(int(std::lround(action[0])), 0, 2);
        std::array<double, 4> ns = rk4(state, avail_torque[std::size_t(a)]);
        ns[0] = wrap(ns[0], -pi, pi);
        ns[1] = wrap(ns[1], -pi, pi);
        ns[2] = bound(ns[2], -max_vel_1, max_vel_1);
        ns[3] = bound(ns[3], -max_vel_2, max_vel_2);
        state = ns;
        ++elapsed_steps;
        // -1 for every step that has not reached the bar: the return counts the steps it took.
        const bool terminated = free_end_above_bar();
        return {observation(), terminated ? 0.0 : -1.0, terminated, elapsed_steps >= max_episode_steps};
    }

    // The two links from the front: pivot '+' in the middle, links '.', joint 'o', free end 'O',
    // and the bar '-' one link's length above the pivot; down is theta1 = 0.
    std::string render() const {
        constexpr int width = 41, height = 21, rows_per_link = 4;  // a column is about half a row high
        std::array<std::string, height> rows;
        rows.fill(std::string(width, ' '));
        const int cx = width / 2, cy = height / 2;
        rows[cy - rows_per_link] = std::string(width, '-');
        auto put = [&](double x, double y, char c) {  // x right, y up, in link lengths
            const int col = cx + int(std::lround(2.0 * rows_per_link * x));
            const int row = cy - int(std::lround(rows_per_link * y));
            if (row >= 0 && row < height && col >= 0 && col < width) rows[row][col] = c;
        };
        const double x1 = portable::sin(state[0]), y1 = -portable::cos(state[0]);
        const double x2 = x1 + portable::sin(state[0] + state[1]), y2 = y1 - portable::cos(state[0] + state[1]);
        for (int k = 1; k < 8; ++k) {
            put(x1 * k / 8.0, y1 * k / 8.0, '.');
            put(x1 + (x2 - x1) * k / 8.0, y1 + (y2 - y1) * k / 8.0, '.');
        }
        put(x1, y1, 'o');
        put(x2, y2, 'O');
        rows[cy][cx] = '+';
        std::string out;
        for (const std::string& r : rows) out += r + "\n";
        char line[112];
        std::snprintf(line, sizeof line, "step %3d  theta1 %+6.1f deg  theta2 %+6.1f deg  free end %+.2f (bar +1)\n",
                      elapsed_steps, state[0] * 180.0 / pi, state[1] * 180.0 / pi, y2);
        return out + line;
    }
};

}  // namespace ppo

#endif  // PPO_EXAMPLES_ACROBOT_HPP
