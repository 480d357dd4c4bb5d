// gradcheck.hpp: what the gradient checks share, the GoogleTest ones (tests/test_helpers.hpp) and
// the program a learner runs (examples/gradcheck.cpp, `make gradcheck`): the central difference
// on a tape, the distance of a network's point from relu's kinks, and a PPO minibatch built so that
// every branch of the loss is taken and none sits on a kink. Why h = 1e-6 and a tolerance of 1e-6:
// see the top of examples/gradcheck.cpp.
#ifndef PPO_TESTS_GRADCHECK_HPP
#define PPO_TESTS_GRADCHECK_HPP

#include "ppo.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace gradcheck {

constexpr double step = 1e-6;         // h of the central difference (f(x + h) - f(x - h)) / 2h
constexpr double tolerance = 1e-6;    // the largest error() a correct gradient may have
constexpr double kink_margin = 1e-3;  // how far every point stays from a kink (relu, max, min, clamp)

// How far the analytic gradient is from the numeric one: relative, with 1 added to the scale, so
// that a gradient near zero is judged by its absolute error (the rounding noise of a difference
// quotient is absolute: it does not shrink with the gradient).
inline double error(double analytic, double numeric) { return std::abs(analytic - numeric) / (1.0 + std::abs(numeric)); }

// The graph under check: given the tape and its leaves (made before the mark), build the graph and
// return its root. It is called again after every rewind, so it must only read the leaves.
using Build = std::function<ppo::Var(ppo::Tape&, const std::vector<ppo::Var>&)>;

// The central difference of the root with respect to each leaf: move the leaf's value on the tape
// by +-h, rewind, rebuild, read the root.
inline std::vector<double> central_differences(ppo::Tape& t, const std::vector<ppo::Var>& leaves, const Build& build) {
    std::vector<double> numeric;
    for (const ppo::Var& leaf : leaves) {
        const double saved = t.value(leaf.index);
        t.value(leaf.index) = saved + step;
        t.rewind();
        const double up = build(t, leaves).value();
        t.value(leaf.index) = saved - step;
        t.rewind();
        const double down = build(t, leaves).value();
        t.value(leaf.index) = saved;
        numeric.push_back((up - down) / (2.0 * step));
    }
    t.rewind();
    return numeric;
}

// How close the hidden pre-activations of a relu network come to the kink at 0, at input x
// (infinity for tanh, which has none). `params` in the network's own layout (W[in][out], then b).
template <class Net>
double closest_to_kink(const double* params, const double* x) {
    if (Net::activation != ppo::Activation::Relu) return HUGE_VAL;
    std::array<double, Net::max_width> in{}, z{};
    std::copy(x, x + Net::inputs, in.begin());
    double closest = HUGE_VAL;
    for (int l = 0; l + 1 < Net::num_layers; ++l) {  // the output layer is linear: no kink
        const int n_in = Net::widths[std::size_t(l)], n_out = Net::widths[std::size_t(l + 1)];
        const double* w = params + Net::offsets[std::size_t(l)];
        ppo::layer_forward_plain(w, w + n_in * n_out, in.data(), n_in, n_out, z.data());
        for (int o = 0; o < n_out; ++o) closest = std::min(closest, std::abs(z[std::size_t(o)]));
        ppo::activate(Net::activation, z.data(), n_out);
        std::copy(z.begin(), z.begin() + n_out, in.begin());
    }
    return closest;
}

// A memory buffer of 8 rows and a minibatch of 6 of them.
template <class Model>
struct LossFixture {
    static constexpr int rows = 8;  // the buffer; the minibatch picks 6 of its rows
    static constexpr int batch = 6;
    static constexpr int obs_dim = Model::obs_dim, action_size = Model::action_size;
    std::array<int, batch> indices{5, 2, 7, 0, 3, 6};  // rows 1 and 4 are not in the minibatch
    std::array<double, rows * obs_dim> observations{};
    std::array<double, rows * action_size> actions{};
    std::array<double, rows> old_log_probs{}, advantages{}, returns{}, old_values{};

    ppo::Minibatch minibatch() const {
        return {batch, indices.data(), observations.data(), actions.data(), old_log_probs.data(),
                advantages.data(), returns.data(), old_values.data()};
    }
};

// A random model and a minibatch built so that every branch of the loss is taken by some row and
// no row sits within kink_margin of a kink:
//   rows 0, 1: the ratio is past the clip range in the direction the advantage favours (clipped,
//              zero policy gradient); rows 2, 3: past it the other way (not clipped); rows 4, 5:
//              inside the range. The value moves past the value clip in rows 0, 1 and 4.
template <class Model>
void make_loss_case(Model& model, LossFixture<Model>& f, std::uint64_t seed, double clip) {
    using Policy = typename Model::Policy;
    ppo::Rng rng(seed);
    model.initialize(rng, 1.0, 1.0, 0.0);
    for (int i = 0; i < Model::num_params; ++i) model.params()[i] *= 1.5;
    if constexpr (!Policy::discrete)
        for (int j = 0; j < Policy::num_own_params; ++j) model.params()[Model::own_offset + j] = rng.uniform(-1.0, 0.5);

    // Rows that the minibatch must not read are NaN: reading one would make the loss NaN.
    const double nan = std::nan("");
    f.observations.fill(nan);
    f.actions.fill(nan);
    f.old_log_probs.fill(nan);
    f.advantages.fill(nan);
    f.returns.fill(nan);
    f.old_values.fill(nan);

    const std::array<double, 6> log_ratio{0.35, -0.4, 0.35, -0.4, 0.05, -0.1};  // ratio = exp(this)
    const std::array<double, 6> advantage{1.5, -1.2, -0.9, 1.1, 0.3, -0.4};
    const std::array<double, 6> value_move{0.4, -0.35, 0.1, -0.05, 0.3, -0.12};  // V - V_old
    for (int k = 0; k < f.batch; ++k) {
        const int row = f.indices[std::size_t(k)];
        double* obs = &f.observations[std::size_t(row * Model::obs_dim)];
        do {
            for (int i = 0; i < Model::obs_dim; ++i) obs[i] = rng.normal();
        } while (std::min(closest_to_kink<typename Model::Actor>(model.params() + Model::actor_offset, obs),
                          closest_to_kink<typename Model::Critic>(model.params() + Model::critic_offset, obs)) < 10 * kink_margin);

        std::array<double, Policy::actor_outputs> out{};
        model.actor_outputs(obs, out.data());
        double* action = &f.actions[std::size_t(row * Model::action_size)];
        if constexpr (Policy::discrete) action[0] = rng.below(Policy::actor_outputs);
        else
            for (int j = 0; j < Policy::action_size; ++j)
                action[j] = out[std::size_t(j)] + ppo::portable::exp(model.own_params()[j]) * rng.normal();
        const double log_p = Policy::log_prob(out.data(), model.own_params(), action);
        f.old_log_probs[std::size_t(row)] = log_p - (log_ratio[std::size_t(k)] + rng.uniform(-0.03, 0.03));
        f.advantages[std::size_t(row)] = advantage[std::size_t(k)] * rng.uniform(0.8, 1.2);

        const double v = model.value(obs);
        const double move = value_move[std::size_t(k)] + rng.uniform(-0.03, 0.03);
        f.old_values[std::size_t(row)] = v - move;
        const double clipped = f.old_values[std::size_t(row)] + std::clamp(move, -clip, clip);
        // Where the value moved past the clip, the two squared errors of the clipped value loss are
        // different functions and must not tie. (Inside the clip they are the same function.)
        const bool value_clipped = std::abs(move) > clip;
        double ret = 0;
        do {
            ret = v + rng.uniform(-2, 2);
        } while (value_clipped && std::abs((v - ret) * (v - ret) - (clipped - ret) * (clipped - ret)) < 10 * kink_margin);
        f.returns[std::size_t(row)] = ret;
    }
}

}  // namespace gradcheck

#endif  // PPO_TESTS_GRADCHECK_HPP
