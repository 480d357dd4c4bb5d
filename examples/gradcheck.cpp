// gradcheck.cpp: watch the autograd's gradients being checked, one op, layer, network, policy and
// loss at a time. Run it with `make gradcheck`; it exits with 0 if every check passes, 1 if any
// fails, and names the ones that failed in its last line.
//
// A check. Backward gives the analytic gradient dL/dx of a result L with respect to each input x.
// The numeric one needs no calculus, only two more evaluations of L:
//     (L(x + h) - L(x - h)) / 2h
// the central difference. Both are printed side by side, with their difference, measured as
//     error = |analytic - numeric| / (1 + |numeric|)
// (relative for large gradients, absolute for small ones, whose rounding noise does not shrink
// with them). A block passes if its worst error is below the tolerance, 1e-6.
//
// Why h = 1e-6 and 1e-6. The central difference is wrong in two ways. Truncation: by Taylor,
// L(x + h) - L(x - h) = 2h L'(x) + h^3 L'''(x) / 3 + ..., so the quotient is off by h^2 L''' / 6,
// about 1e-13 at h = 1e-6. Rounding: L(x +- h) are each computed with an error of a few eps |L|
// (eps = 2.2e-16, double precision), and the difference is divided by 2h, so the quotient is off
// by about eps |L| / h, about 1e-10 for a loss of order 1. The two balance near h = eps^(1/3),
// about 1e-5; h = 1e-6 gives a little more rounding in exchange for staying far inside the margin
// around kinks (below). So a correct gradient shows errors of 1e-12 to 1e-9 (see the output). A
// wrong backward rule is wrong by about the size of the gradient itself, an error of 1e-2 to 1.
// The tolerance 1e-6 sits between the two, three orders of magnitude from either.
//
// Kinks. relu at 0, max and min where their inputs tie, clamp at its bounds: there the function
// has no derivative, and a difference quotient that straddles the kink measures the average of
// the two slopes, not either one. Every point below stays at least 1e-3 (a thousand h) from any
// kink, so that x - h and x + h always fall on the same side.
//
// Every tape check backpropagates from dL/dy = 0.7 at its result y (tape.backward(y, 0.7)), as if
// y fed a loss L = 0.7 y: a rule that forgot to multiply by the gradient g arriving from above
// would then fail. The PPO loss is checked as the update computes it, with loss_and_gradients.
//
// Everything is fixed (the points, the seeds of ppo::Rng), so the output is the same at every run.
#include "ppo.hpp"
#include "tests/gradcheck.hpp"  // the central difference, the relu kink distance, the loss's minibatch

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

namespace {

using ppo::Activation;
using ppo::Tape;
using ppo::Var;

constexpr double seed_gradient = 0.7;  // dL/dy at the result of every tape check
constexpr int shown = 4;               // the gradients printed per block (all of them are checked)

// One checked gradient: what it is of, and its two values.
struct Gradient {
    std::string name;
    double analytic, numeric;
};

struct Summary {
    int checks = 0;
    std::vector<std::string> failed;
};

// A NaN (from a rule that divides by zero, say) counts as the worst error there is.
double error_of(const Gradient& g) {
    const double e = gradcheck::error(g.analytic, g.numeric);
    return std::isnan(e) ? HUGE_VAL : e;
}

// Which gradients a block prints: `count` of the n, spread evenly over the list, always with the worst.
std::vector<std::size_t> pick_shown(std::size_t n, std::size_t worst, int count) {
    std::vector<std::size_t> pick;
    if (n <= std::size_t(count)) {
        for (std::size_t i = 0; i < n; ++i) pick.push_back(i);
        return pick;
    }
    for (int k = 0; k < count; ++k) pick.push_back(std::size_t(k) * (n - 1) / std::size_t(count - 1));
    auto distance = [worst](std::size_t i) { return i > worst ? i - worst : worst - i; };
    std::size_t nearest = 0;  // the worst one takes the place of the one nearest to it
    for (std::size_t k = 1; k < pick.size(); ++k)
        if (distance(pick[k]) < distance(pick[nearest])) nearest = k;
    pick[nearest] = worst;
    return pick;
}

// One block: its name and what it checks; a few of its gradients, analytic and numeric side by
// side with their error; the worst error over all of them, and PASS or FAIL.
void report(Summary& summary, const std::string& name, const std::string& what, const std::vector<Gradient>& gradients,
            int max_shown = shown) {
    std::size_t worst = 0;
    for (std::size_t i = 0; i < gradients.size(); ++i)
        if (error_of(gradients[i]) > error_of(gradients[worst])) worst = i;
    const double worst_error = error_of(gradients[worst]);
    const bool pass = worst_error < gradcheck::tolerance;
    std::printf("%-15s %s\n", name.c_str(), what.c_str());
    for (std::size_t i : pick_shown(gradients.size(), worst, max_shown))
        std::printf("  %-17s %+.11e  %+.11e  %.1e\n", gradients[i].name.c_str(), gradients[i].analytic,
                    gradients[i].numeric, error_of(gradients[i]));
    char verdict[96];
    std::snprintf(verdict, sizeof verdict, "  worst of %zu: %.1e (%s)", gradients.size(), worst_error, gradients[worst].name.c_str());
    std::printf("%-66s %s\n", verdict, pass ? "PASS" : "FAIL");
    ++summary.checks;
    if (!pass) summary.failed.push_back(name);
}

// The gradients of a graph on the tape: `build` makes it from leaves with the values `x`, named
// `names`; backward from dL/dy = 0.7 at its result gives the analytic ones, and moving each leaf
// by +-h and building again the numeric ones.
std::vector<Gradient> tape_gradients(const std::vector<double>& x, const std::vector<std::string>& names,
                                     const gradcheck::Build& build, int capacity = 256) {
    Tape t(capacity);
    std::vector<Var> leaves;
    for (double v : x) leaves.push_back(t.constant(v));
    t.set_mark();
    t.backward(build(t, leaves), seed_gradient);
    std::vector<double> analytic;
    for (const Var& leaf : leaves) analytic.push_back(leaf.grad());
    const std::vector<double> numeric = gradcheck::central_differences(t, leaves, build);  // dy/dx
    std::vector<Gradient> gradients;
    for (std::size_t i = 0; i < x.size(); ++i) gradients.push_back({names[i], analytic[i], seed_gradient * numeric[i]});
    return gradients;
}

// Several lists as one: the gradients of several checks in one block, the names of several leaves.
template <class T>
std::vector<T> joined(std::initializer_list<std::vector<T>> parts) {
    std::vector<T> all;
    for (const std::vector<T>& part : parts) all.insert(all.end(), part.begin(), part.end());
    return all;
}

// The names of a network's parameters, layer by layer: W1[i][o] (input i to output o), b1[o], ...
template <class Net>
std::string parameter_name(int k) {
    int l = 0;
    while (k >= Net::offsets[std::size_t(l + 1)]) ++l;
    const int in = Net::widths[std::size_t(l)], out = Net::widths[std::size_t(l + 1)], j = k - Net::offsets[std::size_t(l)];
    const std::string layer = std::to_string(l + 1);
    if (j < in * out) return "W" + layer + "[" + std::to_string(j / out) + "][" + std::to_string(j % out) + "]";
    return "b" + layer + "[" + std::to_string(j - in * out) + "]";
}
// A network's widths, input to output: "3-5-4-2".
template <class Net>
std::string shape() {
    std::string text;
    for (int w : Net::widths) text += (text.empty() ? "" : "-") + std::to_string(w);
    return text;
}
std::vector<std::string> indexed(const std::string& name, int n) {
    std::vector<std::string> names;
    for (int i = 0; i < n; ++i) names.push_back(name + "[" + std::to_string(i) + "]");
    return names;
}

// L = c . y over `count` outputs starting at `y`, with fixed weights c: one number from many.
Var weighted_sum(Tape& t, int y, int count) {
    const int c = t.size();
    for (int k = 0; k < count; ++k) t.constant(0.9 - 0.5 * k);
    return ppo::dot(t, c, y, count);
}

// ---- 2.2 the ops ---------------------------------------------------------------------------------

void check_ops(Summary& s) {
    const double a = 0.62, b = -1.35, c = 1.7;  // b is a divisor, away from 0; a and b do not tie
    const std::vector<double> ab{a, b};
    const std::vector<std::string> names_ab{"d/da", "d/db"}, name_a{"d/da"};
    const std::string at_ab = "at a = 0.62, b = -1.35", at_a = "at a = 0.62";
    using Leaves = const std::vector<Var>&;
    report(s, "add", "y = a + b " + at_ab, tape_gradients(ab, names_ab, [](Tape&, Leaves v) { return v[0] + v[1]; }));
    report(s, "sub", "y = a - b " + at_ab, tape_gradients(ab, names_ab, [](Tape&, Leaves v) { return v[0] - v[1]; }));
    report(s, "mul", "y = a * b " + at_ab, tape_gradients(ab, names_ab, [](Tape&, Leaves v) { return v[0] * v[1]; }));
    report(s, "div", "y = a / b " + at_ab, tape_gradients(ab, names_ab, [](Tape&, Leaves v) { return v[0] / v[1]; }));
    report(s, "neg", "y = -a " + at_a, tape_gradients({a}, name_a, [](Tape&, Leaves v) { return -v[0]; }));
    report(s, "exp", "y = exp(a) " + at_a, tape_gradients({a}, name_a, [](Tape&, Leaves v) { return exp(v[0]); }));
    report(s, "log", "y = log(a) " + at_a, tape_gradients({a}, name_a, [](Tape&, Leaves v) { return log(v[0]); }));
    report(s, "tanh", "y = tanh(a) " + at_a, tape_gradients({a}, name_a, [](Tape&, Leaves v) { return tanh(v[0]); }));
    const auto relu = [](Tape&, Leaves v) { return ppo::relu(v[0]); };
    report(s, "relu", "y = max(a, 0) on both sides of its kink at 0",
           joined<Gradient>({tape_gradients({a}, {"d/da, a = 0.62"}, relu), tape_gradients({-0.4}, {"d/da, a = -0.4"}, relu)}));
    report(s, "square", "y = a^2 " + at_a, tape_gradients({a}, name_a, [](Tape&, Leaves v) { return square(v[0]); }));
    report(s, "max", "y = max(a, b) " + at_ab, tape_gradients(ab, names_ab, [](Tape&, Leaves v) { return max(v[0], v[1]); }));
    report(s, "min", "y = min(a, b) " + at_ab, tape_gradients(ab, names_ab, [](Tape&, Leaves v) { return min(v[0], v[1]); }));
    const auto clamp = [](Tape&, Leaves v) { return ppo::clamp(v[0], -0.5, 0.5); };
    report(s, "clamp", "y = clamp(a, -0.5, 0.5) below, inside and above",
           joined<Gradient>({tape_gradients({-0.9}, {"d/da, a = -0.9"}, clamp), tape_gradients({0.3}, {"d/da, a = 0.3"}, clamp),
                             tape_gradients({0.8}, {"d/da, a = 0.8"}, clamp)}));
    // The neuron: leaves w[0..3), x[0..3), bias.
    report(s, "dot", "y = tanh(bias + w . x), 3 inputs",
           tape_gradients({0.5, -0.3, 0.8, 0.9, 0.4, -0.7, 0.1}, joined<std::string>({indexed("w", 3), indexed("x", 3), {"bias"}}),
                          [](Tape& t, Leaves v) { return ppo::dot(t, v[0].index, v[3].index, 3, v[6].index, Activation::Tanh); }));
    report(s, "logsumexp", "y = log(sum_i exp(x[i])), 4 inputs",
           tape_gradients({0.3, -1.2, 2.0, 0.7}, indexed("x", 4), [](Tape& t, Leaves v) { return ppo::logsumexp(t, v[0].index, 4); }));
    const std::vector<double> just_a{a};
    report(s, "with double", "y = a + c, a - c, c - a, c * a, a * c at a = 0.62, c = 1.7",
           joined<Gradient>({tape_gradients(just_a, {"a + c: d/da"}, [c](Tape&, Leaves v) { return v[0] + c; }),
                             tape_gradients(just_a, {"a - c: d/da"}, [c](Tape&, Leaves v) { return v[0] - c; }),
                             tape_gradients(just_a, {"c - a: d/da"}, [c](Tape&, Leaves v) { return c - v[0]; }),
                             tape_gradients(just_a, {"c * a: d/da"}, [c](Tape&, Leaves v) { return c * v[0]; }),
                             tape_gradients(just_a, {"a * c: d/da"}, [c](Tape&, Leaves v) { return v[0] * c; })}),
           5);  // one gradient of each form
}

// ---- 2.3 the layer, 3 the networks ----------------------------------------------------------------

void check_layer(Summary& s) {
    constexpr int In = 3, Out = 4;
    ppo::Rng rng(1);
    std::vector<double> x;  // leaves: W[in][out], b[out], then the inputs
    for (int i = 0; i < In * Out + Out + In; ++i) x.push_back(rng.uniform(-1, 1));
    std::vector<std::string> names;
    for (int i = 0; i < In * Out; ++i) names.push_back("W[" + std::to_string(i / Out) + "][" + std::to_string(i % Out) + "]");
    names = joined<std::string>({names, indexed("b", Out), indexed("x", In)});
    report(s, "layer", "y = tanh(b + W x), 3 inputs, 4 outputs; L = c . y",
           tape_gradients(x, names, [](Tape& t, const std::vector<Var>&) {
               return weighted_sum(t, ppo::layer<In, Out>(t, 0, In * Out + Out, Activation::Tanh, true), Out);
           }));
}

template <class Net>
void check_network(Summary& s, const std::string& name, std::uint64_t seed) {
    constexpr int P = Net::num_params, In = Net::inputs;
    ppo::Rng rng(seed);
    std::vector<double> x(std::size_t(P + In));  // leaves: the parameters, then the input
    do {  // twice PyTorch's initialization, so that some relus are off; no pre-activation near 0
        Net::initialize(x.data(), rng);
        for (int i = 0; i < P; ++i) x[std::size_t(i)] *= 2.0;
        for (int i = 0; i < In; ++i) x[std::size_t(P + i)] = rng.normal();
    } while (gradcheck::closest_to_kink<Net>(x.data(), x.data() + P) < 10 * gradcheck::kink_margin);
    std::vector<std::string> names;
    for (int k = 0; k < P; ++k) names.push_back(parameter_name<Net>(k));
    names = joined<std::string>({names, indexed("x", In)});
    report(s, name, std::string(ppo::activation_name(Net::activation)) + " network " + shape<Net>() + ", its input too; L = c . y",
           tape_gradients(x, names, [](Tape& t, const std::vector<Var>&) { return weighted_sum(t, Net::forward(t, 0, P), Net::outputs); }));
}

// ---- 4 the policies --------------------------------------------------------------------------------

void check_policies(Summary& s) {
    using Leaves = const std::vector<Var>&;
    using Categorical = ppo::Categorical<3>;
    const double action = 2;
    const std::vector<double> logits{0.4, -0.9, 1.3};
    report(s, "cat log_prob", "log pi(a = 2) = logit[2] - logsumexp(logits), 3 actions",
           tape_gradients(logits, indexed("logit", 3), [action](Tape& t, Leaves v) { return Categorical::log_prob_entropy(t, v[0].index, 0, &action).log_prob; }));
    report(s, "cat entropy", "H = -sum_i p_i log p_i, 3 actions",
           tape_gradients(logits, indexed("logit", 3), [action](Tape& t, Leaves v) { return Categorical::log_prob_entropy(t, v[0].index, 0, &action).entropy; }));
    using Gaussian = ppo::Gaussian<2>;
    const std::vector<double> mean_log_std{0.3, -0.6, -0.5, 0.2};
    const std::vector<std::string> names = joined<std::string>({indexed("mean", 2), indexed("log_std", 2)});
    const std::array<double, 2> a{0.9, -1.1};
    report(s, "gauss log_prob", "log N(a | mean, exp(log_std)), a = (0.9, -1.1), 2 dimensions",
           tape_gradients(mean_log_std, names, [a](Tape& t, Leaves v) { return Gaussian::log_prob_entropy(t, v[0].index, v[2].index, a.data()).log_prob; }));
    report(s, "gauss entropy", "H = sum_j 0.5 + log sqrt(2 pi) + log_std[j], 2 dimensions",
           tape_gradients(mean_log_std, names, [a](Tape& t, Leaves v) { return Gaussian::log_prob_entropy(t, v[0].index, v[2].index, a.data()).entropy; }));
}

// ---- 9 the whole PPO loss --------------------------------------------------------------------------

// loss_and_gradients on a minibatch of 6 (every branch of the clipped losses taken by some row):
// its gradients against central differences of its loss, for every parameter (but the unused
// zeros that put the critic on a cache line).
template <class Model>
void check_loss(Summary& s, const std::string& name, const std::string& policy, std::uint64_t seed) {
    using Policy = typename Model::Policy;
    using Actor = typename Model::Actor;
    using Critic = typename Model::Critic;
    ppo::LossSettings settings;  // all on: clipped value loss, normalized advantages
    settings.value_coef = 0.7;
    settings.entropy_coef = 0.05;
    auto model = std::make_unique<Model>();
    auto fixture = std::make_unique<gradcheck::LossFixture<Model>>();
    gradcheck::make_loss_case(*model, *fixture, seed, settings.clip_range);
    const ppo::Minibatch batch = fixture->minibatch();
    ppo::loss_and_gradients(*model, batch, settings);
    const std::vector<double> analytic(model->grads(), model->grads() + Model::num_params);
    std::vector<Gradient> gradients;
    for (int i = 0; i < Model::num_params; ++i) {
        std::string parameter;
        if (i < Model::own_offset) parameter = "actor " + parameter_name<Actor>(i);
        else if (i < Model::own_offset + Policy::num_own_params) parameter = "log_std[" + std::to_string(i - Model::own_offset) + "]";
        else if (i < Model::critic_offset) continue;  // padding
        else parameter = "critic " + parameter_name<Critic>(i - Model::critic_offset);
        double& p = model->params()[i];
        const double saved = p;
        p = saved + gradcheck::step;
        const double up = ppo::loss_and_gradients(*model, batch, settings).loss;
        p = saved - gradcheck::step;
        const double down = ppo::loss_and_gradients(*model, batch, settings).loss;
        p = saved;
        gradients.push_back({parameter, analytic[std::size_t(i)], (up - down) / (2.0 * gradcheck::step)});
    }
    report(s, name,
           policy + ", " + ppo::activation_name(Actor::activation) + " actor " + shape<Actor>() + " and critic " + shape<Critic>() +
               ", minibatch of " + std::to_string(fixture->batch),
           gradients);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc > 1) {  // it takes nothing: an argument would be ignored, as if it had been heard
        std::fprintf(stderr, "usage: %s (no arguments: it runs every check)\n", argv[0]);
        return 2;
    }
    std::printf("Gradient check: backward's gradients against central differences (L(x+h) - L(x-h)) / 2h,\n"
                "h = %.0e; error = |analytic - numeric| / (1 + |numeric|); PASS: worst error < %.0e.\n\n",
                gradcheck::step, gradcheck::tolerance);
    std::printf("%-19s %-19s %-19s %s\n", "  gradient", "analytic", "numeric", "error");
    Summary summary;
    check_ops(summary);
    check_layer(summary);
    check_network<ppo::Mlp<3, 2, Activation::Tanh, 5, 4>>(summary, "Mlp tanh", 31);
    check_network<ppo::Mlp<3, 2, Activation::Relu, 5, 4>>(summary, "Mlp relu", 32);
    check_policies(summary);
    using CategoricalModel = ppo::ActorCritic<ppo::Categorical<3>, ppo::Mlp<4, 3, Activation::Tanh, 6>, ppo::Mlp<4, 1, Activation::Tanh, 6>>;
    using GaussianModel = ppo::ActorCritic<ppo::Gaussian<2>, ppo::Mlp<4, 2, Activation::Relu, 6>, ppo::Mlp<4, 1, Activation::Relu, 6>>;
    check_loss<CategoricalModel>(summary, "PPO loss cat", "Categorical<3>", 51);
    check_loss<GaussianModel>(summary, "PPO loss gauss", "Gaussian<2>", 61);

    if (summary.failed.empty()) {
        std::printf("\ngradcheck: %d checks, all PASS\n", summary.checks);
        return 0;
    }
    std::string names;
    for (const std::string& n : summary.failed) names += (names.empty() ? "" : ", ") + n;
    std::printf("\ngradcheck: %zu of %d FAIL: %s\n", summary.failed.size(), summary.checks, names.c_str());
    return 1;
}
