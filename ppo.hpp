// ppo.hpp: Proximal Policy Optimization in one header, C++17, standard library only.
//
// ---- Use ----------------------------------------------------------------------------------------
// The smallest complete program, whole (ppo_cartpole.cpp is this, with what it changes explained):
//
//     #include "ppo.hpp"
//
//     struct Config : ppo::Defaults {  // CleanRL's settings (section 13); list what you change
//         using Env = ppo::CartPole;                                  // or your own, see below
//         using Policy = ppo::Categorical<2>;                         // 2 actions (section 4)
//         using Actor = ppo::Mlp<4, 2, ppo::Activation::Relu, 128>;   // obs -> logits
//         using Critic = ppo::Mlp<4, 1, ppo::Activation::Relu, 128>;  // obs -> V(s)
//         static constexpr double learning_rate_actor = 1e-3, learning_rate_critic = 1e-3;
//         static constexpr bool early_stop = true;
//     };
//
//     int main() {
//         ppo::RunOptions train, replay;       // seed 1, the configuration's budget, 100 evaluation episodes
//         train.save_path = replay.load_path = "cartpole.ckpt";
//         return ppo::run<Config>(train) || ppo::run<Config>(replay);  // train, evaluate, save; load, evaluate
//     }
//
// Build with  g++ -std=c++17 -O2 -ffp-contract=off main.cpp  (the flag keeps the numbers the same
// on every machine, see below). An impossible constant is a compile error saying which; one that
// does not exist (`gama`) is not, since C++ cannot list a struct's members, so the Makefile checks
// the programs' names first (tools/check_config.sh). (tests/use_block_test.sh builds and runs this
// block as it stands here, beside ppo.hpp alone.)
// The programs add tools/ppo_tools.hpp: the command line (flags for the seed, the budget, saving,
// loading and the pictures), the pictures themselves, and the defended writing of every file:
//     int main(int argc, char** argv) { return ppo::run<Config>(ppo::parse_options(argc, argv)); }
//
// An environment is a struct with these members (ppo::CartPole in section 11 is one; yours goes in a
// header of its own, as ppo::Acrobot does in examples/acrobot.hpp):
//     static constexpr const char* name;     shown in the result line
//     static constexpr int obs_dim;          the observation's size
//     static constexpr int num_actions;      discrete (ppo::Categorical<num_actions>): actions 0..n-1
//     static constexpr int action_dim;       continuous (ppo::Gaussian<action_dim>), with
//     static constexpr double action_low, action_high;   the bounds actions are clipped or scaled to
//     static constexpr int max_episode_steps;             its time limit
//     static constexpr double solved_return;              the mean return that counts as solved
//     std::array<double, obs_dim> reset(std::uint64_t seed), reset();   the first observation
//     ppo::StepResult<obs_dim> step(const double* action);  observation, reward, terminated, truncated
//     std::string render() const;                           a text drawing, for --render
// and, for --replay only (an environment without them refuses --replay; tools/ppo_tools.hpp):
//     static constexpr double seconds_per_step;             real time between two steps
//     static ppo::SvgScene svg_scene();                     its picture: still shapes, moving parts
//     std::vector<double> svg_pose() const;                 where each moving part is now
// `terminated` means the task ended (no future reward); `truncated` that the time limit cut it
// (the future is unknown, and training bootstraps from the critic). A member that is missing or
// has the wrong type is one compile error that names it (contract::Check, appendix G).
//
// A policy is ppo::Categorical<K> or ppo::Gaussian<D> (section 4): the actor's outputs are the
// K logits, or the D means (with a learned log standard deviation per dimension).
//
// This file rebuilds, step by step and in the same order, the PyTorch PPO tutorial that the
// project grew from, which it calls the seed (tutorial/README.md walks through both side by side):
//
//   the seed (PyTorch)                       this file
//   ---------------------------------------  ------------------------------------------------
//   torch.manual_seed, torch's math          1. the same numbers everywhere
//   torch's autograd, nn.Linear, Adam        2. autograd   3. networks
//   Categorical (and "use a Gaussian")       4. policies
//   class ActorCritic                        5. the actor-critic
//   class PPOMemory                          6. the memory buffer
//   PPOAgent.select_action                   7. selecting an action
//   PPOAgent.compute_advantages              8. advantages (GAE)
//   PPOAgent.update, optim.Adam              9. the clipped update   10. Adam
//   gym.make("CartPole-v1"), Pendulum, ...   11. environments (CartPole, Pendulum; Acrobot: examples/acrobot.hpp)
//   (best practices: normalization)          12. normalization
//   train()                                  13. training
//   evaluate_agent(), render, main()         14. evaluation and rendering, and the whole run
//   ---------------------------------------  the PPO ends there; the appendices are what it needs:
//   torch.save / load_state_dict             A. saving and loading (the checkpoint's bytes)
//   (the configuration's checks)             B. a configuration that cannot work: compile errors
//   (TensorBoard's logs)                     C. training's extras: the safety, the records
//   (torch's own kernels and math library)   D. portable math   E. the fast layer kernels
//   nn.init.orthogonal_                      F. orthogonal initialization
//   (Python's duck typing)                   G. the environment contract, checked at compile time
//   plt.plot(rewards), the command line      tools/ppo_tools.hpp: the pictures (the curve, the
//   (micrograd's draw_dot)                   dashboard, a replay, one sample's graph), the flags,
//                                            and the defended writing of every file
//
// Everything is double precision, so the tests can compare against PyTorch's float64 numbers to
// about 1e-9. Network sizes are template parameters, so the parameters, gradients, buffers and
// rollout memory are arrays of a size known at compile time; the tape and the minibatch's rows
// (buffers sized once, before training) are the exception, and nothing is allocated while training.
//
// The same seed gives the same run, to the last bit, on every compiler, flag set and CPU. That
// takes three rules, kept throughout: every sum is added in an order written in the source (never
// one that depends on the vector width); a multiply and an add are never fused into one rounding
// (FMA), which compilers do or not depending on flags, so build with -ffp-contract=off (the
// Makefile and CMakeLists.txt always add it); and no C library function whose last bit varies
// between machines feeds training or the physics: exp, log, sin, cos and tanh are our own (section 1, appendix D).
#ifndef PPO_HPP
#define PPO_HPP

#include <algorithm>
#include <array>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>
#if __has_include(<unistd.h>) && __has_include(<sys/stat.h>)
#include <sys/stat.h>  // stat (POSIX): is a checkpoint a regular file, and how large; is an output one
#include <unistd.h>    // isatty, usleep (POSIX): --render's frames on a terminal
#define PPO_HAVE_POSIX 1  // (not <filesystem> and <thread>, which every rebuild of a program would read)
#endif

namespace ppo {

constexpr double pi = 3.14159265358979323846;  // M_PI is POSIX, not standard C++

// =================================================================================================
// 1. The same numbers everywhere: random numbers and the math functions
// =================================================================================================
// The seed seeds torch, numpy and the environment. We have one small generator of our own
// (splitmix64) instead of <random>'s distributions, because the standard leaves their algorithms
// to each library: with our own, the same seed gives the same run on every compiler.
//
// The math functions are ours for the same reason. std::exp and friends are correct to about one
// unit in the last place (ulp), but which bit they round to is the library's choice: glibc picks
// an FMA-compiled variant at run time on CPUs that have FMA, and other libraries round otherwise.
// A difference in one last bit of one step grows until two machines train different agents. These
// use only +, -, *, / and exact bit operations, so they round the same everywhere; the tests check
// each against the correctly rounded value and against std:: (tests/math_test.cpp).

namespace portable {  // appendix D: how each is computed, and why it rounds the same everywhere
inline double exp(double x);
inline double log(double x);
[[gnu::always_inline]] inline double tanh(double x);
inline double sin(double x);
inline double cos(double x);
}  // namespace portable

struct Rng {
    std::uint64_t state;
    explicit Rng(std::uint64_t seed) : state(seed) {}

    std::uint64_t next() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        return z ^ (z >> 31);
    }
    // 53 random bits make every double in [0, 1) on a grid of 2^-53 equally likely.
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }
    double uniform(double low, double high) { return low + (high - low) * uniform(); }
    // Box-Muller; 1 - uniform() lies in (0, 1], so the logarithm is finite.
    double normal() {
        const double radius = std::sqrt(-2.0 * portable::log(1.0 - uniform()));
        return radius * portable::cos(2.0 * pi * uniform());
    }
    int below(int n) { return int(next() % std::uint64_t(n)); }
};

// =================================================================================================
// 2. Autograd: a scalar tape
// =================================================================================================
// PyTorch gave the seed `loss.backward()`. Here is the same idea at its smallest, micrograd's:
// every number the loss is built from is a node that remembers what made it and from what;
// backward walks the nodes in reverse and applies each one's chain rule.
//
// micrograd keeps each node on the heap with a closure for its backward rule. We keep the idea and
// change the storage, for speed:
//
//  - All nodes live in one tape allocated once: arrays of values, gradients and node records,
//    indexed by position. Making a node is writing at the end of the arrays; there is no heap
//    allocation, no shared_ptr and no std::function anywhere in a training step. A node's record
//    holds its backward rule as a plain function pointer: micrograd's `_backward`, without a closure.
//  - Nodes are created in order, so the tape is already topologically sorted: backward is a single
//    loop from the last node down to the first, no graph search.
//  - The network parameters are the first nodes of the tape. PPO's loss is a mean over samples,
//    so we build one sample's graph, backpropagate it (scaled by 1/batch) into the parameters,
//    then rewind the tape to just after the parameters. The tape only ever holds one sample, so
//    it is small and stays in cache.
//
// 2.1 is the tape itself, 2.2 the ops (each one its forward and, inside it, its backward rule), and
// 2.3 the one op that does nearly all the arithmetic, a whole layer of neurons, made fast. (The
// update goes further, sections 3 and 9: the layers of a whole minibatch at once, outside the
// tape, and each sample's loss with the tape's rules written out, the same bits.)

// ---- 2.1 Nodes, the tape and backward ------------------------------------------------------------

class Tape;
struct Node;

// A backward rule. `g` is d loss / d (this node) and `y` this node's value; the rule adds
// g * d(this node) / d(input) to the gradient of each of its inputs. Every op's rule has this one
// signature, so the tape can call any of them.
using BackwardRule = void (*)(Tape& tape, const Node& node, double g, double y);

// The activation a neuron or a layer applies after its sum (2.2, 2.3).
enum class Activation : std::uint8_t { Identity, Relu, Tanh };

// What made a node: its op's name, for the picture of a graph (--graph, tools/ppo_tools.hpp 2.2). Backward
// never reads it; the rule does the work.
enum class Op : std::uint8_t { Leaf, Constant, Add, Sub, Mul, Div, Neg, Exp, Log, Tanh, Relu, Square, Max, Min, Clamp, Dot, LogSumExp, Layer };

// One node's record: its backward rule and which nodes it was made from.
struct Node {
    BackwardRule backward = nullptr;  // none: a leaf (a parameter, an input, a constant)
    std::int32_t a = -1, b = -1, c = -1;  // the tape indices of its inputs (each op says which)
    std::int32_t count = 0;           // dot, logsumexp: the length of their input ranges; layer: inputs
    std::int32_t span = 1;            // consecutive nodes the record covers (a layer: its outputs)
    Activation activation = Activation::Identity;  // dot, layer: applied after the sum
    bool input_gradient = true;       // layer: false when its inputs need none (the observation)
    Op op = Op::Leaf;                 // set by push; a leaf covered by a layer's record keeps Leaf
};
// The op's byte fills padding: a record is half a cache line (less where a pointer is 4 bytes: WebAssembly).
static_assert(sizeof(Node) <= 32, "a node record fits in half a cache line");

// A handle to a node: the tape it lives on and its index. It is what a torch.Tensor of one
// element is to PyTorch, and it is passed by value.
struct Var {
    Tape* tape;
    std::int32_t index;
    double value() const;
    double grad() const;
};

// Doubles that start at a 64-byte boundary: a cache line, and the widest vector register, so
// that no vector load straddles two cache lines (such a load is two loads, and a layer's forward
// is made of them). `grow` keeps the values and makes the new ones zero.
class AlignedDoubles {
public:
    AlignedDoubles() = default;
    explicit AlignedDoubles(std::size_t n) { grow(n); }
    AlignedDoubles(const AlignedDoubles& other) { *this = other; }
    AlignedDoubles& operator=(const AlignedDoubles& other) {
        if (this != &other) {
            data_.reset();
            size_ = 0;
            grow(other.size_);
            if (size_ > 0) std::copy(other.data(), other.data() + size_, data());
        }
        return *this;
    }
    AlignedDoubles(AlignedDoubles&&) = default;
    AlignedDoubles& operator=(AlignedDoubles&&) = default;
    void grow(std::size_t n) {
        if (n <= size_) return;
        double* fresh = static_cast<double*>(::operator new[](n * sizeof(double), std::align_val_t(64)));
        std::fill(fresh, fresh + n, 0.0);
        if (size_ > 0) std::copy(data_.get(), data_.get() + size_, fresh);
        data_.reset(fresh);
        size_ = n;
    }
    double* data() { return data_.get(); }
    const double* data() const { return data_.get(); }
    std::size_t size() const { return size_; }

private:
    struct Free { void operator()(double* p) const { ::operator delete[](p, std::align_val_t(64)); } };
    std::unique_ptr<double[], Free> data_;
    std::size_t size_ = 0;
};

class Tape {
public:
    explicit Tape(int capacity)
        : capacity_(capacity), value_(std::size_t(capacity)), grad_(std::size_t(capacity)),
          node_(std::size_t(capacity)) {}

    int size() const { return size_; }
    double* values() { return value_.data(); }
    double* grads() { return grad_.data(); }
    const double* values() const { return value_.data(); }
    const double* grads() const { return grad_.data(); }
    double& value(int i) { return value_.data()[i]; }
    double& grad(int i) { return grad_.data()[i]; }
    Var var(int i) { return Var{this, i}; }

    // Make `n` consecutive nodes; returns the first. The caller writes their values and records.
    int reserve(int n) {
        if (size_ + n > capacity_) overflow(capacity_);
        const int first = size_;
        size_ += n;
        return first;
    }
    Node& record(int i) { return node_[i]; }
    const Node& record(int i) const { return node_[std::size_t(i)]; }
    // Make one node: what made it, its record and its value. Its gradient is cleared later, by
    // backward. (always_inline: g++ otherwise keeps this call in some ops, where it showed in a profile.)
    [[gnu::always_inline]] Var push(Op op, const Node& record, double v) {
        const int i = reserve(1);
        node_[i] = record;
        node_[i].op = op;
        value(i) = v;
        return Var{this, i};
    }
    Var constant(double v) { return push(Op::Constant, Node{}, v); }

    // Everything pushed before the mark (the parameters) stays; `rewind` comes back to it.
    void set_mark() { mark_ = size_; }
    void rewind() { size_ = mark_; }
    int mark() const { return mark_; }

    void backward(Var root, double seed = 1.0);

private:
    // Out of line, so that reserve() and push() stay small enough to be inlined everywhere.
    [[noreturn]] static void overflow(int capacity);
    int capacity_;
    int size_ = 0;
    int mark_ = 0;
    AlignedDoubles value_, grad_;
    std::vector<Node> node_;
};

inline void Tape::overflow(int capacity) {
    std::fprintf(stderr, "ppo: tape capacity %d exceeded (a graph is bigger than its count)\n", capacity);
    std::abort();
}

inline double Var::value() const { return tape->value(index); }
inline double Var::grad() const { return tape->grad(index); }

// Backpropagate from `root`: clear the gradients of this sample's nodes (everything after the
// mark; the parameters' gradients before it accumulate), seed the root's, then apply every node's
// rule from the last node made down to the mark. Nodes made after the root get no gradient, so
// their rules add nothing. A layer's record, at its last output, covers all its outputs; the
// others are leaves, each visited: jumping by the span would make each step wait to read the record.
inline void Tape::backward(Var root, double seed) {
    std::fill(grads() + mark_, grads() + size_, 0.0);
    grad(root.index) += seed;
    for (int i = size_ - 1; i >= mark_; --i) {
        const Node& n = node_[std::size_t(i)];
        if (n.backward == nullptr) continue;  // a leaf
        if (n.span == 1 && grad(i) == 0.0) continue;  // nothing flows from here (an unused branch, a clipped ratio)
        n.backward(*this, n, grad(i), value(i));
    }
}

// ---- 2.2 The ops: each one makes its node and carries its backward rule ------------------------
// Each op is one unit, as in micrograd: it computes y = f(inputs), and beside it a captureless
// lambda, its `backward`, says how d loss / dy flows back to each input (micrograd's _backward).
// The lambda captures nothing, so it converts to the plain function pointer a record keeps (2.1).

// y = a + b;  dy/da = 1, dy/db = 1
inline Var operator+(Var a, Var b) {
    auto backward = [](Tape& t, const Node& n, double g, double) { t.grad(n.a) += g; t.grad(n.b) += g; };
    return a.tape->push(Op::Add, {backward, a.index, b.index}, a.value() + b.value());
}

// y = a - b;  dy/da = 1, dy/db = -1
inline Var operator-(Var a, Var b) {
    auto backward = [](Tape& t, const Node& n, double g, double) { t.grad(n.a) += g; t.grad(n.b) -= g; };
    return a.tape->push(Op::Sub, {backward, a.index, b.index}, a.value() - b.value());
}

// y = a * b;  dy/da = b, dy/db = a
inline Var operator*(Var a, Var b) {
    auto backward = [](Tape& t, const Node& n, double g, double) {
        t.grad(n.a) += g * t.value(n.b);
        t.grad(n.b) += g * t.value(n.a);
    };
    return a.tape->push(Op::Mul, {backward, a.index, b.index}, a.value() * b.value());
}

// y = a / b;  dy/da = 1/b, dy/db = -a/b^2
inline Var operator/(Var a, Var b) {
    auto backward = [](Tape& t, const Node& n, double g, double) {
        const double b = t.value(n.b);
        t.grad(n.a) += g / b;
        t.grad(n.b) -= g * t.value(n.a) / (b * b);
    };
    return a.tape->push(Op::Div, {backward, a.index, b.index}, a.value() / b.value());
}

// y = -a;  dy/da = -1
inline Var operator-(Var a) {
    auto backward = [](Tape& t, const Node& n, double g, double) { t.grad(n.a) -= g; };
    return a.tape->push(Op::Neg, {backward, a.index}, -a.value());
}

// y = exp(a);  dy/da = exp(a) = y
inline Var exp(Var a) {
    auto backward = [](Tape& t, const Node& n, double g, double y) { t.grad(n.a) += g * y; };
    return a.tape->push(Op::Exp, {backward, a.index}, portable::exp(a.value()));
}

// y = log(a);  dy/da = 1/a
inline Var log(Var a) {
    auto backward = [](Tape& t, const Node& n, double g, double) { t.grad(n.a) += g / t.value(n.a); };
    return a.tape->push(Op::Log, {backward, a.index}, portable::log(a.value()));
}

// y = tanh(a);  dy/da = 1 - y^2
inline Var tanh(Var a) {
    auto backward = [](Tape& t, const Node& n, double g, double y) { t.grad(n.a) += g * (1.0 - y * y); };
    return a.tape->push(Op::Tanh, {backward, a.index}, portable::tanh(a.value()));
}

// y = max(a, 0);  dy/da = 1 where a > 0, else 0 (PyTorch's choice at a = 0)
inline Var relu(Var a) {
    auto backward = [](Tape& t, const Node& n, double g, double y) { if (y > 0.0) t.grad(n.a) += g; };
    return a.tape->push(Op::Relu, {backward, a.index}, a.value() > 0.0 ? a.value() : 0.0);
}

// y = a^2;  dy/da = 2a
inline Var square(Var a) {
    auto backward = [](Tape& t, const Node& n, double g, double) { t.grad(n.a) += 2.0 * g * t.value(n.a); };
    return a.tape->push(Op::Square, {backward, a.index}, a.value() * a.value());
}

// y = max(a, b) and min(a, b): the gradient goes to the chosen input. On a tie PyTorch's
// torch.max/torch.min split it in half, and so do we, so that gradients match theirs exactly.
// (One rule serves both, so it is a named function rather than each op's lambda; section 9's
// fast loss calls it on plain numbers.)
inline void max_min_backward(double a, double b, double y, double g, double& grad_a, double& grad_b) {
    if (a == b) { grad_a += 0.5 * g; grad_b += 0.5 * g; return; }
    (y == a ? grad_a : grad_b) += g;
}
inline void backward_chosen(Tape& t, const Node& n, double g, double y) {
    max_min_backward(t.value(n.a), t.value(n.b), y, g, t.grad(n.a), t.grad(n.b));
}
inline Var max(Var a, Var b) { return a.tape->push(Op::Max, {backward_chosen, a.index, b.index}, std::max(a.value(), b.value())); }
inline Var min(Var a, Var b) { return a.tape->push(Op::Min, {backward_chosen, a.index, b.index}, std::min(a.value(), b.value())); }

// y = clamp(a, low, high);  dy/da = 1 where low <= a <= high (inclusive, as torch.clamp), else 0.
// The bounds are constants, kept as leaf nodes so the node record stays three indices.
inline Var clamp(Var a, double low, double high) {
    auto backward = [](Tape& t, const Node& n, double g, double) {
        const double x = t.value(n.a);
        if (x >= t.value(n.b) && x <= t.value(n.c)) t.grad(n.a) += g;
    };
    Tape& t = *a.tape;
    const Var lo = t.constant(low), hi = t.constant(high);
    return t.push(Op::Clamp, {backward, a.index, lo.index, hi.index}, std::min(std::max(a.value(), low), high));
}

// The activations, applied in place over n values, and their slopes in terms of the output y
// (which is what the tape keeps): relu' = 1 where y > 0 (PyTorch's choice at 0), tanh' = 1 - y^2.
// g++ vectorizes these loops only when told that floating-point exceptions are not trapped
// (-fno-trapping-math, in the Makefile and CMakeLists.txt); without it they run one value at a time,
// to the same result.
inline void activate(Activation activation, double* v, int n) {
    if (activation == Activation::Relu)
        for (int i = 0; i < n; ++i) v[i] = v[i] > 0.0 ? v[i] : 0.0;
    else if (activation == Activation::Tanh)
        for (int i = 0; i < n; ++i) v[i] = portable::tanh(v[i]);
}
inline double activation_slope(Activation activation, double y) {
    switch (activation) {
        case Activation::Relu: return y > 0.0 ? 1.0 : 0.0;
        case Activation::Tanh: return 1.0 - y * y;
        default: return 1.0;
    }
}

// The neuron: y = act(bias + w[0] x[0] + ... + w[n-1] x[n-1]), where w and x are `count`
// consecutive nodes starting at `w`, `x` (bias < 0: none). With z the sum and act' = dy/dz:
// dy/dw[i] = act' x[i], dy/dx[i] = act' w[i], dy/dbias = act'. One node instead of the 2n + 1
// that products and sums would make. This is the plain version of 2.3's layer, which the tests
// compare it with; the categorical policy also uses it, for the entropy's sum.
inline Var dot(Tape& t, int w, int x, int count, int bias = -1, Activation activation = Activation::Identity) {
    auto backward = [](Tape& tape, const Node& n, double g, double y) {
        g *= activation_slope(n.activation, y);
        for (int i = 0; i < n.count; ++i) tape.grad(n.a + i) += g * tape.value(n.b + i);
        for (int i = 0; i < n.count; ++i) tape.grad(n.b + i) += g * tape.value(n.a + i);
        if (n.c >= 0) tape.grad(n.c) += g;
    };
    double v = bias >= 0 ? t.value(bias) : 0.0;
    for (int i = 0; i < count; ++i) v += t.value(w + i) * t.value(x + i);
    activate(activation, &v, 1);
    return t.push(Op::Dot, {backward, w, x, bias, count, 1, activation}, v);
}

// y = log(sum_i exp(x[i])) over `count` consecutive nodes, computed as m + log(sum exp(x - m))
// with m = max x so that no exp overflows.  dy/dx[i] = exp(x[i] - y), the softmax.
inline Var logsumexp(Tape& t, int x, int count) {
    auto backward = [](Tape& tape, const Node& n, double g, double y) {
        for (int i = 0; i < n.count; ++i) tape.grad(n.a + i) += g * portable::exp(tape.value(n.a + i) - y);
    };
    const double* v = &t.value(x);
    const double m = *std::max_element(v, v + count);
    double sum = 0.0;
    for (int i = 0; i < count; ++i) sum += portable::exp(v[i] - m);
    return t.push(Op::LogSumExp, {backward, x, -1, -1, count}, m + portable::log(sum));
}

// Mixed with plain numbers: the number becomes a constant leaf.
inline Var operator+(Var a, double b) { return a + a.tape->constant(b); }
inline Var operator-(Var a, double b) { return a - a.tape->constant(b); }
inline Var operator-(double a, Var b) { return b.tape->constant(a) - b; }
inline Var operator*(double a, Var b) { return b.tape->constant(a) * b; }
inline Var operator*(Var a, double b) { return a * a.tape->constant(b); }

// ---- 2.3 The fast op: a whole layer of neurons as one record --------------------------------------
// A layer z = b + W x, y = act(z), with `In` inputs and `Out` outputs, does nearly all of PPO's
// arithmetic. Built of Out neurons (2.2) it would be correct and slow. The layer op keeps what the
// tape teaches, each output is a node with its value and gradient, and changes how the work is
// done:
//  - one record for the layer, at its last output, so backward takes one step for all of it;
//  - the weights are stored W[in][out] (PyTorch's nn.Linear stores W[out][in]), so the outputs are
//    consecutive in memory and computed side by side in the CPU's vector lanes;
//  - no gradient for inputs that need none (the observation, an input to no parameter).
// Below, each kernel's plain loop, the one to read, stands beside the fast kernel's declaration;
// the fast ones, defined in appendix E, also serve the networks' minibatch passes (section 3).
// Every sum is added in an order fixed by the source and the layer's sizes, never by the vector
// width, so the results are the same bits on every machine (see the top of the file).

// The plain layer forward, for reference (the tests compare the fast one with it):
// z[o] = b[o] + sum_i W[i][o] x[i], one running sum per output.
inline void layer_forward_plain(const double* w, const double* b, const double* x, int in, int out, double* z) {
    for (int o = 0; o < out; ++o) {
        double s = b[o];
        for (int i = 0; i < in; ++i) s += w[i * out + o] * x[i];
        z[o] = s;
    }
}
// The fast layer forward: the same sums, several outputs at a time in the vector lanes (appendix E).
template <int In, int Out>
void layer_forward(const double* w, const double* b, const double* x, double* z);

// The weight gradient of one sample, plain: dW[i][o] += x[i] dz[o] (a rank-1 update of all of W).
inline void add_outer_product(double* grad_w, const double* x, const double* dz, int in, int out) {
    for (int i = 0; i < in; ++i)
        for (int o = 0; o < out; ++o) grad_w[i * out + o] += x[i] * dz[o];
}

// The weight gradient of a minibatch, fast: dW[i][o] += sum_s x[s][i] dz[s][o], each entry added
// over the samples in order, as the per-sample updates add it (appendix E). x is [samples][In],
// dz [samples][Out]; and the bias gradient the same way, db[o] += sum_s dz[s][o].
template <int In, int Out>
void sum_weight_gradient(const double* x, const double* dz, int samples, double* grad_w);
template <int Out>
void sum_bias_gradient(const double* dz, int samples, double* grad_b);

// The input gradient, plain: dx[i] += sum_o W[i][o] dz[o], one running sum per input.
inline void add_input_gradient_plain(const double* w, const double* dz, int in, int out, double* grad_x) {
    for (int i = 0; i < in; ++i) {
        double s = 0.0;
        for (int o = 0; o < out; ++o) s += w[i * out + o] * dz[o];
        grad_x[i] += s;
    }
}

// The input gradient, fast: each dx[i] split into eight partial sums added in a fixed tree
// (appendix E); and for a minibatch, from W transposed once (wt[o][i]), the same sums in the same
// order. dz_rows is [samples][Out], grad_x_rows [samples][In].
// (With `Add` false, dx is written rather than added to: what adding to zeros would give, since
// these sums are never -0.)
template <int In, int Out, bool Add = true>
void add_input_gradient(const double* w, const double* dz, double* grad_x);
template <int In, int Out, bool Add = true>
void add_input_gradient_rows(const double* wt, const double* dz_rows, int samples, double* grad_x_rows);

// The gradient at a layer's sums from the gradient at its outputs: dz = dy * act'(y).
// Two outputs at a time, both read before either is written: dz may be grad_y itself (the
// minibatch pass works in place), and so the compiler may put the pair in one vector. (Written one
// at a time, clang could not tell that a store leaves the next loads alone and, for WebAssembly,
// chose relu's value with a branch per output, which the CPU often mispredicts: whether an output
// is positive is close to random.)
template <int Out, class Rule>
void sum_gradient_pairs(const double* y, const double* grad_y, double* dz, Rule dz_of) {
    for (int o = 0; o + 1 < Out; o += 2) {
        const double y0 = y[o], y1 = y[o + 1], g0 = grad_y[o], g1 = grad_y[o + 1];
        dz[o] = dz_of(y0, g0);
        dz[o + 1] = dz_of(y1, g1);
    }
    if constexpr (Out % 2 != 0) dz[Out - 1] = dz_of(y[Out - 1], grad_y[Out - 1]);
}
template <int Out>
void sum_gradient(Activation activation, const double* y, const double* grad_y, double* dz) {
    if (activation == Activation::Relu)
        sum_gradient_pairs<Out>(y, grad_y, dz, [](double y_o, double g) { return y_o > 0.0 ? g : 0.0; });
    else if (activation == Activation::Tanh)
        sum_gradient_pairs<Out>(y, grad_y, dz, [](double y_o, double g) { return g * (1.0 - y_o * y_o); });
    else
        sum_gradient_pairs<Out>(y, grad_y, dz, [](double, double g) { return g; });
}

// The layer's backward rule. Its record: a = its weights (W, then b), b = its first input,
// c = its first output, count = In, span = Out. With dz = dy * act'(y), the gradient at the sums:
// db += dz; dx[i] += sum_o W[i][o] dz[o] (if the inputs need it); dW += x dz^T.
template <int In, int Out>
void backward_layer(Tape& t, const Node& n, double, double) {
    std::array<double, Out> dz;
    sum_gradient<Out>(n.activation, &t.value(n.c), &t.grad(n.c), dz.data());
    const double* w = &t.value(n.a);
    double* grad_w = &t.grad(n.a);
    double* grad_b = grad_w + In * Out;
    for (int o = 0; o < Out; ++o) grad_b[o] += dz[o];
    if (n.input_gradient) add_input_gradient<In, Out>(w, dz.data(), &t.grad(n.b));
    add_outer_product(grad_w, &t.value(n.b), dz.data(), In, Out);
}

// The layer's forward: Out nodes for y = act(b + W x), from the weights at `weights` and the In
// consecutive nodes at `x`. Returns the first output.
template <int In, int Out>
int layer(Tape& t, int weights, int x, Activation activation, bool input_gradient) {
    const int first = t.reserve(Out);
    const double* w = &t.value(weights);
    layer_forward<In, Out>(w, w + In * Out, &t.value(x), &t.value(first));
    activate(activation, &t.value(first), Out);
    for (int o = 0; o + 1 < Out; ++o) t.record(first + o) = Node{};  // leaves: the record below covers them
    t.record(first + Out - 1) = Node{backward_layer<In, Out>, weights, x, first, In, Out, activation, input_gradient, Op::Layer};
    return first;
}

// =================================================================================================
// 3. Networks: linear layers and multilayer perceptrons with compile-time sizes
// =================================================================================================
// The seed's nn.Sequential(nn.Linear(4, 128), nn.ReLU(), nn.Linear(128, 2)) becomes
// Mlp<4, 2, Activation::Relu, 128>: input size, output size, activation, then the hidden widths
// (any number of them). The parameters are a flat array, layer by layer: W[in][out] row-major,
// then b[out], so a layer computes z[o] = b[o] + sum_i W[i][o] x[i]. (PyTorch's order is W[out][in];
// to_torch and from_torch convert, for the reference vectors.)
//
// The network does not own its parameters: they live at the front of the tape (section 2), and
// the network knows only its layout. It has three forwards, with the same sums, so their values
// are identical: on plain arrays, for acting and evaluating (no gradient, no tape); on the tape,
// for the loss as sample_loss_naive builds it; and over a minibatch, for training's update (below).

inline const char* activation_name(Activation a) {
    return a == Activation::Relu ? "relu" : a == Activation::Tanh ? "tanh" : "identity";
}

// CleanRL's initialization: torch.nn.init.orthogonal_(W, gain) fills W (rows x cols, PyTorch's
// [out][in]) with a matrix of orthonormal rows or columns times `gain` (appendix F says how).
inline void orthogonal_matrix(int rows, int cols, double gain, Rng& rng, double* w);

// CleanRL's gain for the hidden layers, sqrt(2) (torch's recommended gain for relu; CleanRL keeps
// it for tanh too). The output layers' gains are the configuration's last-layer scales.
constexpr double orthogonal_hidden_gain = 1.4142135623730951;

template <int In, int Out, Activation Act, int... Hidden>
struct Mlp {
    static_assert(In > 0 && Out > 0 && ((Hidden > 0) && ...), "layer widths must be positive");
    static constexpr int inputs = In;
    static constexpr int outputs = Out;
    static constexpr Activation activation = Act;
    static constexpr int num_layers = int(sizeof...(Hidden)) + 1;
    static constexpr std::array<int, num_layers + 1> widths{In, Hidden..., Out};
    // Where layer l's parameters start; the last entry is the total.
    static constexpr std::array<int, num_layers + 1> offsets = [] {
        std::array<int, num_layers + 1> at{};
        for (int l = 0; l < num_layers; ++l) at[l + 1] = at[l] + widths[l] * widths[l + 1] + widths[l + 1];
        return at;
    }();
    static constexpr int num_params = offsets[num_layers];
    static constexpr int max_width = [] {
        int m = 0;
        for (int w : widths) m = std::max(m, w);
        return m;
    }();
    // Nodes one forward pass puts on the tape: one per unit.
    static constexpr int tape_nodes = [] {
        int n = 0;
        for (int l = 0; l < num_layers; ++l) n += widths[l + 1];
        return n;
    }();
    static constexpr Activation layer_activation(int l) { return l + 1 == num_layers ? Activation::Identity : Act; }
    // Floating-point operations counted from the sizes (a multiply and an add per weight), for
    // `make bench`'s GFLOP/s: a forward; a backward (the weight gradient, and the input gradient of
    // every layer but the first, whose input is the observation).
    static constexpr long long forward_flop = [] {
        long long n = 0;
        for (int l = 0; l < num_layers; ++l) n += 2LL * widths[l] * widths[l + 1];
        return n;
    }();
    static constexpr long long backward_flop = 2 * forward_flop - 2LL * widths[0] * widths[1];

    // PyTorch's default nn.Linear initialization: W and b uniform in +-1/sqrt(fan_in).
    // `last_layer_scale` multiplies the final layer's weights (CleanRL uses 0.01 for the actor,
    // so the first policy is near uniform); 1 is PyTorch's default.
    static void initialize(double* params, Rng& rng, double last_layer_scale = 1.0) {
        for (int l = 0; l < num_layers; ++l) {
            const int in = widths[l], out = widths[l + 1];
            const double bound = 1.0 / std::sqrt(double(in));
            const double scale = (l + 1 == num_layers) ? last_layer_scale : 1.0;
            for (int i = 0; i < out * in; ++i) *params++ = scale * rng.uniform(-bound, bound);
            for (int i = 0; i < out; ++i) *params++ = rng.uniform(-bound, bound);
        }
    }

    // CleanRL's layer_init: orthogonal weights (orthogonal_matrix, above) with gain sqrt(2) in the hidden layers and
    // `last_layer_gain` in the last, biases 0.
    static void initialize_orthogonal(double* params, Rng& rng, double last_layer_gain) {
        std::vector<double> torch_w(std::size_t(max_width) * std::size_t(max_width));
        for (int l = 0; l < num_layers; ++l) {
            const int in = widths[l], out = widths[l + 1];
            const double gain = (l + 1 == num_layers) ? last_layer_gain : orthogonal_hidden_gain;
            orthogonal_matrix(out, in, gain, rng, torch_w.data());  // PyTorch's W[out][in]
            double* w = params + offsets[l];
            for (int o = 0; o < out; ++o)
                for (int i = 0; i < in; ++i) w[i * out + o] = torch_w[std::size_t(o) * in + i];  // ours: W[in][out]
            std::fill(w + in * out, w + in * out + out, 0.0);
        }
    }

    // PyTorch's layout (W[out][in] per layer) to ours (W[in][out]) and back; biases are the same.
    static void from_torch(const double* torch, double* ours) { convert(torch, ours, true); }
    static void to_torch(const double* ours, double* torch) { convert(ours, torch, false); }

    // Forward on plain arrays: x[In] -> y[Out], one layer after another (L counts at compile time,
    // so each layer's sizes are constants and its buffer is on the stack).
    template <int L = 0>
    static void forward(const double* params, const double* x, double* y) {
        constexpr int in = widths[L], out = widths[L + 1];
        const double* w = params + offsets[L];
        if constexpr (L + 1 == num_layers) {
            layer_forward<in, out>(w, w + in * out, x, y);  // the output layer is linear
        } else {
            std::array<double, out> hidden;
            layer_forward<in, out>(w, w + in * out, x, hidden.data());
            activate(Act, hidden.data(), out);
            forward<L + 1>(params, hidden.data(), y);
        }
    }

    // Forward on the tape: `params` is the tape index of the first parameter, `x` of the first of
    // In consecutive input nodes; `input_gradient` is false when those need no gradient (an
    // observation). One layer node per layer. Returns the index of the first of Out output nodes.
    template <int L = 0>
    static int forward(Tape& tape, int params, int x, bool input_gradient = true) {
        const int first = layer<widths[L], widths[L + 1]>(tape, params + offsets[L], x, layer_activation(L), input_gradient);
        if constexpr (L + 1 == num_layers) return first;
        else return forward<L + 1>(tape, params, first, true);
    }

    // The minibatch passes, for the update (section 9). The tape's forward above builds one
    // sample's graph, and the plain update (settings.batched_layers false) builds every sample's
    // so; but then every weight is read once per sample. These passes take the whole minibatch
    // through one layer before the next, so each layer's weights are read from the fastest cache
    // for all its samples. Every number comes from the same kernels in the same order as on the
    // tape: the same bits. (Defined in appendix E, beside the kernels they call.)
    struct Rows;  // y[l]: the values entering layer l, a row per sample; grad: d loss / d y
    // rows.y[0] holds the inputs; fills every later y.
    template <int L = 0>
    static void forward_rows(const double* params, Rows& rows, int samples);
    // rows.grad[num_layers] holds d loss / d output of each sample; adds d loss / d parameter to
    // `grads`, layer by layer from the last (each grad row becomes the gradient at the sums, dz).
    template <int L = num_layers - 1>
    static void backward_rows(const double* params, double* grads, Rows& rows, int samples);

private:
    static void convert(const double* from, double* to, bool from_torch) {
        for (int l = 0; l < num_layers; ++l) {
            const int in = widths[l], out = widths[l + 1];
            const double* f = from + offsets[l];
            double* t = to + offsets[l];
            for (int o = 0; o < out; ++o)
                for (int i = 0; i < in; ++i) {
                    if (from_torch) t[i * out + o] = f[o * in + i];
                    else t[o * in + i] = f[i * out + o];
                }
            std::copy(f + in * out, f + in * out + out, t + in * out);
        }
    }
};
// =================================================================================================
// 4. Policies: how the actor's outputs become a distribution over actions
// =================================================================================================
// The seed ends its actor in nn.Softmax and hands the probabilities to Categorical. We keep
// the actor's outputs as logits and work with log-softmax (logit - logsumexp), which never takes
// the log of a probability that rounded to zero. For continuous actions the seed says "use a
// Gaussian actor": a diagonal Gaussian whose mean is the actor's output and whose log standard
// deviation is a learned vector that does not depend on the state.
//
// A policy says how many numbers an action takes (`action_size`), how many parameters of its
// own it has (`num_own_params`: none, or log_std), and gives, on plain arrays: sample, log_prob,
// the deterministic action; and for the loss, log_prob and entropy, on the tape and written out.

// What a policy's log_prob_entropy makes on the tape: log pi(action) and the entropy, and where the
// action's nodes start (-1 if the action is not a node: a categorical one picks a log-probability).
struct PolicyTerms {
    Var log_prob, entropy;
    int first_action;
};

template <int NumActions>
struct Categorical {
    static_assert(NumActions >= 2, "a categorical policy needs at least two actions");
    static constexpr bool discrete = true;
    static constexpr int actor_outputs = NumActions;
    static constexpr int action_size = 1;        // the action index, stored as a double
    static constexpr int num_own_params = 0;
    static constexpr int tape_nodes = 3 * NumActions + 4;

    static void initialize_own(double*, double) {}

    // log_softmax(logits)[i] = logits[i] - logsumexp(logits)
    static void log_softmax(const double* logits, double* out) {
        const double m = *std::max_element(logits, logits + NumActions);
        double sum = 0.0;
        for (int i = 0; i < NumActions; ++i) sum += portable::exp(logits[i] - m);
        const double lse = m + portable::log(sum);
        for (int i = 0; i < NumActions; ++i) out[i] = logits[i] - lse;
    }
    // Draw an action (inverse transform: the first action whose cumulative probability passes u).
    static double sample(const double* logits, const double*, Rng& rng, double* action) {
        std::array<double, NumActions> log_p{};
        log_softmax(logits, log_p.data());
        const double u = rng.uniform();
        double cumulative = 0.0;
        int chosen = NumActions - 1;
        for (int i = 0; i < NumActions; ++i) {
            cumulative += portable::exp(log_p[i]);
            if (u < cumulative) { chosen = i; break; }
        }
        action[0] = chosen;
        return log_p[chosen];
    }
    static double log_prob(const double* logits, const double*, const double* action) {
        std::array<double, NumActions> log_p{};
        log_softmax(logits, log_p.data());
        return log_p[int(action[0])];
    }
    static double entropy(const double* logits, const double*) {
        std::array<double, NumActions> log_p{};
        log_softmax(logits, log_p.data());
        double h = 0.0;
        for (double lp : log_p) h -= portable::exp(lp) * lp;
        return h;
    }
    // The evaluation's torch.argmax(probs): the most likely action.
    static void deterministic(const double* logits, const double*, double* action) {
        action[0] = double(std::max_element(logits, logits + NumActions) - logits);
    }

    // On the tape: log pi(action) = logit[a] - lse, entropy = -sum_i p_i log p_i with
    // p_i = exp(log p_i). The log-probabilities and probabilities are laid out as two consecutive
    // runs so that the sum is one dot node.
    static PolicyTerms log_prob_entropy(Tape& t, int logits, int, const double* action) {
        const Var lse = logsumexp(t, logits, NumActions);
        const int first_log_p = t.size();
        for (int i = 0; i < NumActions; ++i) t.var(logits + i) - lse;
        const int first_p = t.size();
        for (int i = 0; i < NumActions; ++i) exp(t.var(first_log_p + i));
        const Var entropy = -dot(t, first_p, first_log_p, NumActions);
        return {t.var(first_log_p + int(action[0])), entropy, -1};  // the action picks a node: it is none
    }

    // The same two terms on plain numbers, and their backward written out: the update's fast path
    // (section 9). Every value and every gradient is computed as the tape's nodes and rules above
    // compute it, in the tape's order, so the bits are the same (tests/autograd_test.cpp).
    struct Terms {
        double log_prob, entropy;
        std::array<double, NumActions> log_p, p;
        int action;
    };
    static Terms terms(const double* logits, const double*, const double* action) {
        Terms t{};
        log_softmax(logits, t.log_p.data());  // the logsumexp node's value, then the log_p nodes'
        for (int i = 0; i < NumActions; ++i) t.p[i] = portable::exp(t.log_p[i]);
        double p_log_p = 0.0;
        for (int i = 0; i < NumActions; ++i) p_log_p += t.p[i] * t.log_p[i];
        t.action = int(action[0]);
        t.log_prob = t.log_p[t.action];
        t.entropy = -p_log_p;
        return t;
    }
    // From d loss / d log_prob and d loss / d entropy to d loss / d logit (`grad_logits`, set
    // here); the nodes in the tape's reverse order, each skipped, as there, when its gradient is 0.
    static void terms_backward(const Terms& t, double grad_log_prob, double grad_entropy, double* grad_logits, double*) {
        std::array<double, NumActions> grad_log_p{}, grad_p{};
        double grad_lse = 0.0;
        grad_log_p[t.action] += grad_log_prob;  // log_ratio = log_p[action] - old, made after the entropy
        const double grad_p_log_p = -grad_entropy;
        if (grad_p_log_p != 0.0) {  // the dot node
            for (int i = 0; i < NumActions; ++i) grad_p[i] += grad_p_log_p * t.log_p[i];
            for (int i = 0; i < NumActions; ++i) grad_log_p[i] += grad_p_log_p * t.p[i];
        }
        for (int i = NumActions - 1; i >= 0; --i)  // p = exp(log_p)
            if (grad_p[i] != 0.0) grad_log_p[i] += grad_p[i] * t.p[i];
        for (int i = 0; i < NumActions; ++i) grad_logits[i] = 0.0;
        for (int i = NumActions - 1; i >= 0; --i)  // log_p = logit - lse
            if (grad_log_p[i] != 0.0) { grad_logits[i] += grad_log_p[i]; grad_lse -= grad_log_p[i]; }
        if (grad_lse != 0.0)  // the softmax, exp(logit - lse): p, computed so above
            for (int i = 0; i < NumActions; ++i) grad_logits[i] += grad_lse * t.p[i];
    }
};

template <int ActionDim>
struct Gaussian {
    static_assert(ActionDim >= 1, "a Gaussian policy needs at least one action dimension");
    static constexpr bool discrete = false;
    static constexpr int actor_outputs = ActionDim;
    static constexpr int action_size = ActionDim;
    static constexpr int num_own_params = ActionDim;  // log_std, one per action dimension
    static constexpr int tape_nodes = 14 * ActionDim + 2;
    static constexpr double half_log_two_pi = 0.91893853320467274178;  // 0.5 * log(2 pi)

    static void initialize_own(double* log_std, double initial_log_std) {
        for (int i = 0; i < ActionDim; ++i) log_std[i] = initial_log_std;
    }
    // log N(a | mean, std) = sum_j -(a_j - mean_j)^2 / (2 std_j^2) - log std_j - log sqrt(2 pi)
    static double log_prob(const double* mean, const double* log_std, const double* action) {
        double total = 0.0;
        for (int j = 0; j < ActionDim; ++j) {
            const double z = (action[j] - mean[j]) / portable::exp(log_std[j]);
            total += -0.5 * z * z - log_std[j] - half_log_two_pi;
        }
        return total;
    }
    static double sample(const double* mean, const double* log_std, Rng& rng, double* action) {
        for (int j = 0; j < ActionDim; ++j) action[j] = mean[j] + portable::exp(log_std[j]) * rng.normal();
        return log_prob(mean, log_std, action);
    }
    // The entropy of a Gaussian does not depend on the mean: sum_j 0.5 + log sqrt(2 pi) + log std_j.
    static double entropy(const double*, const double* log_std) {
        double h = 0.0;
        for (int j = 0; j < ActionDim; ++j) h += 0.5 + half_log_two_pi + log_std[j];
        return h;
    }
    static void deterministic(const double* mean, const double*, double* action) {
        for (int j = 0; j < ActionDim; ++j) action[j] = mean[j];
    }

    static PolicyTerms log_prob_entropy(Tape& t, int mean, int log_std, const double* action) {
        const int first_action = t.size();  // the action is an input: ActionDim leaves
        for (int j = 0; j < ActionDim; ++j) t.constant(action[j]);
        Var log_p = t.constant(0.0), entropy = t.constant(0.0);
        for (int j = 0; j < ActionDim; ++j) {
            const Var ls = t.var(log_std + j);
            const Var z = (t.var(first_action + j) - t.var(mean + j)) / exp(ls);
            log_p = log_p + (-0.5 * square(z) - ls - half_log_two_pi);
            entropy = entropy + (ls + (0.5 + half_log_two_pi));
        }
        return {log_p, entropy, first_action};
    }

    // The same two terms on plain numbers, and their backward written out, as Categorical's: the
    // tape's values, rules and order exactly (each product as the tape groups it: -0.5 * (z * z)).
    struct Terms {
        double log_prob, entropy;
        std::array<double, ActionDim> diff, sigma, z;  // action - mean, exp(log_std), diff / sigma
    };
    static Terms terms(const double* mean, const double* log_std, const double* action) {
        Terms t{};
        for (int j = 0; j < ActionDim; ++j) {
            t.diff[j] = action[j] - mean[j];
            t.sigma[j] = portable::exp(log_std[j]);
            t.z[j] = t.diff[j] / t.sigma[j];
            t.log_prob = t.log_prob + ((-0.5 * (t.z[j] * t.z[j]) - log_std[j]) - half_log_two_pi);
            t.entropy = t.entropy + (log_std[j] + (0.5 + half_log_two_pi));
        }
        return t;
    }
    // From d loss / d log_prob and d loss / d entropy to d loss / d mean (`grad_mean`, set here)
    // and d loss / d log_std, added to `grad_log_std` (the parameters' gradients, which
    // accumulate over the minibatch) one rule at a time, in the tape's order.
    static void terms_backward(const Terms& t, double grad_log_prob, double grad_entropy, double* grad_mean, double* grad_log_std) {
        for (int j = ActionDim - 1; j >= 0; --j) {
            grad_mean[j] = 0.0;
            if (grad_entropy != 0.0) grad_log_std[j] += grad_entropy;  // entropy's log_std + constant
            if (grad_log_prob == 0.0) continue;
            grad_log_std[j] -= grad_log_prob;  // log_prob's - log_std
            const double grad_square = grad_log_prob * -0.5;
            if (grad_square == 0.0) continue;
            const double grad_z = 2.0 * grad_square * t.z[j];
            if (grad_z == 0.0) continue;
            const double grad_diff = grad_z / t.sigma[j];  // z = diff / sigma
            const double grad_sigma = 0.0 - grad_z * t.diff[j] / (t.sigma[j] * t.sigma[j]);
            if (grad_sigma != 0.0) grad_log_std[j] += grad_sigma * t.sigma[j];  // sigma = exp(log_std)
            if (grad_diff != 0.0) grad_mean[j] -= grad_diff;               // diff = action - mean
        }
    }
};

// =================================================================================================
// 5. The actor-critic
// =================================================================================================
// The seed's ActorCritic holds two networks that read the same state: the actor (the policy)
// and the critic (the value V(s)). So does ours. Its parameters sit at the front of the tape in
// the order [actor | policy's own (log_std) | critic], the order of the reference vectors, with
// up to 7 unused zeros before the critic so that it starts on a cache line.
// The seed's forward(x) returns (probs, value); ours has the same on plain arrays
// (`actor_outputs`, `value`) and, for the loss (section 9), over a minibatch or on the tape.

template <class PolicyT, class ActorNet, class CriticNet>
struct ActorCritic {
    using Policy = PolicyT;
    using Actor = ActorNet;
    using Critic = CriticNet;
    static_assert(ActorNet::inputs == CriticNet::inputs, "actor and critic must read the same observation");
    static_assert(ActorNet::outputs == Policy::actor_outputs, "the actor's outputs must match the policy");
    static_assert(CriticNet::outputs == 1, "the critic outputs one value");

    static constexpr int obs_dim = ActorNet::inputs;
    static constexpr int action_size = Policy::action_size;
    static constexpr int actor_offset = 0;
    static constexpr int own_offset = ActorNet::num_params;
    // The critic starts on a cache line (a multiple of 8 doubles): its weights' rows then do too.
    static constexpr int critic_offset = (own_offset + Policy::num_own_params + 7) / 8 * 8;
    static constexpr int num_params = critic_offset + CriticNet::num_params;
    static constexpr long long forward_flop = ActorNet::forward_flop + CriticNet::forward_flop;      // per step acted
    static constexpr long long update_flop = forward_flop + ActorNet::backward_flop + CriticNet::backward_flop;  // per sample
    // One sample's graph: the observation leaves, both networks, the policy's log-prob and
    // entropy, and the loss itself (about 40 nodes, counted generously).
    static constexpr int loss_nodes = 64;
    static constexpr int tape_capacity =
        num_params + obs_dim + ActorNet::tape_nodes + CriticNet::tape_nodes + Policy::tape_nodes + loss_nodes;

    Tape tape{tape_capacity};

    ActorCritic() {
        for (int i = 0; i < num_params; ++i) tape.constant(0.0);
        tape.set_mark();
    }
    double* params() { return tape.values(); }
    const double* params() const { return tape.values(); }
    double* grads() { return tape.grads(); }

    // PyTorch's default init, or with `orthogonal` CleanRL's (section 3), where the last-layer
    // scales are the output layers' gains (CleanRL: 0.01 for the actor, 1 for the critic).
    void initialize(Rng& rng, double actor_last_layer_scale, double critic_last_layer_scale,
                    double initial_log_std, bool orthogonal = false) {
        if (orthogonal) ActorNet::initialize_orthogonal(params() + actor_offset, rng, actor_last_layer_scale);
        else ActorNet::initialize(params() + actor_offset, rng, actor_last_layer_scale);
        Policy::initialize_own(params() + own_offset, initial_log_std);
        if (orthogonal) CriticNet::initialize_orthogonal(params() + critic_offset, rng, critic_last_layer_scale);
        else CriticNet::initialize(params() + critic_offset, rng, critic_last_layer_scale);
    }

    void actor_outputs(const double* obs, double* out) const { ActorNet::forward(params() + actor_offset, obs, out); }
    double value(const double* obs) const {
        double v = 0.0;
        CriticNet::forward(params() + critic_offset, obs, &v);
        return v;
    }
    const double* own_params() const { return params() + own_offset; }

    // For the update (section 9): both networks' minibatch passes (section 3), and each sample's
    // outputs on the tape. The rows are made before training so that training allocates nothing
    // (forward_minibatch asks for them again, and they are there).
    typename ActorNet::Rows actor_rows;
    typename CriticNet::Rows critic_rows;
    void reserve_minibatch(int samples) {
        actor_rows.reserve(samples);
        critic_rows.reserve(samples);
    }
    // Both networks' forward for the observations at rows indices[0..samples) of `observations`.
    void forward_minibatch(const double* observations, const int* indices, int samples) {
        reserve_minibatch(samples);
        for (int k = 0; k < samples; ++k) {
            const double* o = observations + indices[k] * obs_dim;
            std::copy(o, o + obs_dim, actor_rows.y[0].data() + k * obs_dim);
            std::copy(o, o + obs_dim, critic_rows.y[0].data() + k * obs_dim);
        }
        ActorNet::forward_rows(params() + actor_offset, actor_rows, samples);
        CriticNet::forward_rows(params() + critic_offset, critic_rows, samples);
    }
    // Sample k's network outputs on the tape, the plain version's: the observation as leaves
    // (they need no gradient: they are not parameters), then both forwards. Returns {the actor's
    // first output, the value}.
    std::pair<int, int> outputs_on_tape(const double* obs) {
        const int first_obs = tape.size();
        for (int i = 0; i < obs_dim; ++i) tape.constant(obs[i]);
        return {ActorNet::forward(tape, actor_offset, first_obs, false), CriticNet::forward(tape, critic_offset, first_obs, false)};
    }
    // After forward_minibatch: sample k's outputs, and where the update's fast path puts the
    // gradients at them for backward_minibatch.
    const double* actor_output(int k) { return actor_rows.y[ActorNet::num_layers].data() + k * ActorNet::outputs; }
    double* actor_output_grad(int k) { return actor_rows.grad[ActorNet::num_layers].data() + k * ActorNet::outputs; }
    double value_output(int k) { return critic_rows.y[CriticNet::num_layers].data()[k]; }
    double& value_output_grad(int k) { return critic_rows.grad[CriticNet::num_layers].data()[k]; }
    // Both networks' backward for the minibatch: adds to the parameters' gradients.
    void backward_minibatch(int samples) {
        ActorNet::backward_rows(params() + actor_offset, grads() + actor_offset, actor_rows, samples);
        CriticNet::backward_rows(params() + critic_offset, grads() + critic_offset, critic_rows, samples);
    }
};

// =================================================================================================
// 6. The memory buffer
// =================================================================================================
// The seed's PPOMemory appends to Python lists and keeps one `dones` flag. Ours is a fixed
// block of arrays, NumEnvs x NumSteps (env-major: each environment's steps are consecutive, so
// its advantages are one backward pass over contiguous memory). Two differences matter:
//  - `terminated` and `truncated` are kept apart. A pole that fell (terminated) has no future
//    reward; an episode cut by the 500-step limit (truncated) would have gone on, so its return is
//    bootstrapped from the value of the observation it was cut at, kept in `bootstrap_values`.
//  - What we store are plain numbers. The seed stored tensors that still carried their graph,
//    which is what makes its second backward fail; here there is no graph to carry.

template <class Model, int NumEnvs, int NumSteps>
struct Memory {
    static constexpr int size = NumEnvs * NumSteps;
    static constexpr int obs_dim = Model::obs_dim;
    static constexpr int action_size = Model::action_size;

    std::array<double, size * obs_dim> observations{};     // [env][step][obs_dim], as the networks saw them
    std::array<double, size * action_size> actions{};      // [env][step][action_size], as sampled
    std::array<double, size> log_probs{};                  // log pi_old(action | observation)
    std::array<double, size> values{};                     // V_old(observation)
    std::array<double, size> rewards{};                    // as given to the learner (maybe scaled)
    std::array<std::uint8_t, size> terminated{};
    std::array<std::uint8_t, size> truncated{};
    std::array<double, size> bootstrap_values{};           // V(final observation) where truncated
    std::array<double, NumEnvs> last_values{};             // V(observation after the last step)
    std::array<double, size> advantages{};
    std::array<double, size> returns{};

    static int slot(int env, int step) { return env * NumSteps + step; }
};

// =================================================================================================
// 7. Selecting an action
// =================================================================================================
// The seed's select_action runs the network, samples from the distribution and appends to
// memory. Ours does the same on plain arrays: no tape, since acting needs no gradient (the
// seed would have needed torch.no_grad() here). It returns log pi(action) and V(s), which the
// caller writes into the memory buffer.

struct ActionChoice {
    double log_prob;
    double value;
};

template <class Model>
ActionChoice select_action(const Model& model, const double* obs, Rng& rng, double* action) {
    std::array<double, Model::Policy::actor_outputs> out{};
    model.actor_outputs(obs, out.data());
    const double log_prob = Model::Policy::sample(out.data(), model.own_params(), rng, action);
    return {log_prob, model.value(obs)};
}

template <class Model>
void deterministic_action(const Model& model, const double* obs, double* action) {
    std::array<double, Model::Policy::actor_outputs> out{};
    model.actor_outputs(obs, out.data());
    Model::Policy::deterministic(out.data(), model.own_params(), action);
}

// =================================================================================================
// 8. Advantages: GAE(lambda)
// =================================================================================================
// The seed's compute_advantages is the discounted return minus the value, with lambda = 1:
//     A_t = r_t + gamma * V(s_{t+1}) - V(s_t) + gamma * A_{t+1}
// It used `next_value` (the last value of the rollout) for every step instead of V(s_{t+1}), and
// treated a time limit like a failure. Generalized Advantage Estimation fixes both and adds lambda,
// which trades bias (lambda near 0: trust the critic) against variance (lambda = 1: trust the
// rewards). Walking backwards over one environment's steps:
//     next_value = 0                      if the episode terminated at t
//                = bootstrap_values[t]    if it was truncated at t (the time limit)
//                = values[t+1]            otherwise (last_value after the final step)
//     delta_t = r_t + gamma * next_value - V(s_t)
//     A_t     = delta_t + gamma * lambda * (1 - done_t) * A_{t+1}
// and the critic's target is returns_t = A_t + V(s_t). With `bootstrap_truncated` false (RLtools'
// GAE), a step cut by the time limit gets A_t = 0 and returns_t = V(s_t) instead: its reward is
// dropped rather than bootstrapped.

inline void compute_advantages(int steps, const double* rewards, const double* values,
                               const std::uint8_t* terminated, const std::uint8_t* truncated,
                               const double* bootstrap_values, double last_value, double gamma,
                               double lambda, double* advantages, double* returns,
                               bool bootstrap_truncated = true) {
    double next_advantage = 0.0;
    for (int t = steps - 1; t >= 0; --t) {
        if (truncated[t] && !bootstrap_truncated) {
            // RLtools' choice (above); the steps before it build on that zero advantage.
            next_advantage = 0.0;
            advantages[t] = 0.0;
            returns[t] = values[t];
            continue;
        }
        double next_value = (t + 1 < steps) ? values[t + 1] : last_value;
        if (terminated[t]) next_value = 0.0;
        else if (truncated[t]) next_value = bootstrap_values[t];
        const bool done = terminated[t] || truncated[t];
        const double delta = rewards[t] + gamma * next_value - values[t];
        next_advantage = delta + gamma * lambda * (done ? 0.0 : 1.0) * next_advantage;
        advantages[t] = next_advantage;
        returns[t] = next_advantage + values[t];
    }
}

// =================================================================================================
// 9. The clipped update
// =================================================================================================
// The seed's update runs 5 epochs over the whole rollout at once. CleanRL's ppo.py, which we
// follow, shuffles the rollout into minibatches and adds the details that make PPO work in
// practice. For one minibatch of B samples:
//
//     ratio     = exp(log pi(a|s) - log pi_old(a|s))
//     adv       = normalize ? (A - mean A) / (std A + 1e-8) : A        (over the minibatch)
//     pg_loss   = mean(max(-adv * ratio, -adv * clamp(ratio, 1 - clip, 1 + clip)))
//     v_loss    = 0.5 * mean((V(s) - returns)^2)       (or its clipped form, see below)
//     loss      = pg_loss - entropy_coef * mean(entropy) + value_coef * v_loss
//
// The max of the two negated surrogates is the min of the surrogates: once the ratio has moved
// past 1 +- clip in the direction the advantage favours, the clamped term wins and its gradient
// is zero: past the clip, a sample stops asking for more. It is not a hard wall: the weights are
// shared, so other samples' gradients can still carry its ratio beyond 1 +- clip, and its entropy
// and value terms still reach the networks (clipfrac counts how often the ratio is outside).
//
// The loss is a mean of per-sample terms, so each sample's is built and backpropagated on its own,
// seeded with 1/B (section 2). Training computes the same bits faster (sample_loss_fast, below).

struct LossSettings {
    double clip_range = 0.2;          // epsilon in clamp(ratio, 1 - epsilon, 1 + epsilon)
    double value_coef = 0.5;          // weight of the value loss
    double entropy_coef = 0.01;       // weight of the entropy bonus
    bool clip_value_loss = true;      // CleanRL's clipped value loss
    bool normalize_advantages = true; // per minibatch
    bool advantage_std_unbiased = true;  // their std divides by n - 1 (torch.std); false: by n (RLtools)
    bool batched_layers = true;  // false: the layers on the tape too, sample by sample (the plain version), same bits
};

// The statistics CleanRL logs, for one minibatch.
struct LossStats {
    double pg_loss = 0, v_loss = 0, entropy = 0, loss = 0, approx_kl = 0, old_approx_kl = 0, clipfrac = 0;
};

// A minibatch: `size` rows of the memory buffer, picked by `indices`.
struct Minibatch {
    int size;
    const int* indices;
    const double* observations;  // [row][obs_dim]
    const double* actions;       // [row][action_size]
    const double* old_log_probs;
    const double* advantages;
    const double* returns;
    const double* old_values;
};

// The advantages' mean and standard deviation over the minibatch, for their normalization
// (0 and 1: none).
struct AdvantageScale {
    double mean = 0.0, std = 1.0;
};
inline AdvantageScale advantage_scale(const Minibatch& batch, const LossSettings& settings) {
    AdvantageScale scale;
    if (!settings.normalize_advantages) return scale;
    for (int k = 0; k < batch.size; ++k) scale.mean += batch.advantages[batch.indices[k]];
    scale.mean /= batch.size;
    double sum_sq = 0.0;
    for (int k = 0; k < batch.size; ++k) {
        const double d = batch.advantages[batch.indices[k]] - scale.mean;
        sum_sq += d * d;
    }
    // torch.std is unbiased (n - 1); RLtools divides by n.
    scale.std = std::sqrt(sum_sq / (settings.advantage_std_unbiased ? batch.size - 1 : batch.size)) + 1e-8;
    return scale;
}

// One sample's loss, built on the tape: every named node of the formulas above, which the
// statistics read and the picture of the graph (--graph, tools/ppo_tools.hpp 2.2) labels.
struct SampleLoss {
    int first_node;         // the sample's first node on the tape
    int first_observation;  // its observation's obs_dim leaves
    int actor_out, critic_out;   // the networks' first outputs
    PolicyTerms policy;          // log pi(action) and the entropy
    Var old_log_prob, log_ratio, ratio, advantage, unclipped, clipped, pg_loss;
    Var value, returns, unclipped_squared_error, squared_error, v_loss, loss;
    // With the clipped value loss (else their tapes are null); squared_error is then the larger.
    Var old_value, clipped_value, clipped_squared_error;
};

// The loss is computed in two ways that give the same bits, as llm.c keeps a naive kernel beside
// the fast one. sample_loss_naive is the reference, and the one to read first: sample k's whole
// graph on the tape, from its observation through both networks to the loss, which
// `tape.backward` then differentiates (and --graph draws). sample_loss_fast, which training runs,
// starts from the networks' outputs of the minibatch's pass (section 3) and does, on plain
// numbers, what the tape would do for the rest: the same values, then each node's backward rule
// written out, in the tape's order, down to the gradients at the outputs.
template <class Model>
SampleLoss sample_loss_naive(Model& model, const Minibatch& batch, int k, const LossSettings& settings, const AdvantageScale& scale) {
    Tape& tape = model.tape;
    const int row = batch.indices[k];
    const double clip = settings.clip_range;
    const int first_node = tape.size();
    const std::pair<int, int> outputs = model.outputs_on_tape(batch.observations + row * Model::obs_dim);
    const int actor_out = outputs.first, critic_out = outputs.second;

    // The policy term.
    const PolicyTerms policy = Model::Policy::log_prob_entropy(tape, actor_out, Model::own_offset, batch.actions + row * Model::action_size);
    const Var old_log_prob = tape.constant(batch.old_log_probs[row]);
    const Var log_ratio = policy.log_prob - old_log_prob;
    const Var ratio = exp(log_ratio);
    const Var advantage = tape.constant((batch.advantages[row] - scale.mean) / scale.std);
    const Var minus_advantage = -advantage;
    const Var unclipped = minus_advantage * ratio;
    const Var clipped = minus_advantage * clamp(ratio, 1.0 - clip, 1.0 + clip);
    const Var pg_loss = max(unclipped, clipped);

    // The value term. Clipped, the new value may move at most `clip` from the old one before
    // the loss stops rewarding it; the max keeps whichever error is larger (pessimistic).
    const Var value = tape.var(critic_out);
    const Var returns = tape.constant(batch.returns[row]);
    Var squared_error = square(value - returns);
    const Var unclipped_squared_error = squared_error;
    Var old_value{nullptr, -1}, clipped_value{nullptr, -1}, clipped_squared_error{nullptr, -1};
    if (settings.clip_value_loss) {
        old_value = tape.constant(batch.old_values[row]);
        clipped_value = clamp(value - old_value, -clip, clip) + old_value;
        clipped_squared_error = square(clipped_value - returns);
        squared_error = max(squared_error, clipped_squared_error);
    }
    const Var v_loss = 0.5 * squared_error;

    const Var loss = pg_loss - settings.entropy_coef * policy.entropy + settings.value_coef * v_loss;
    return {first_node, first_node, actor_out, critic_out, policy, old_log_prob, log_ratio, ratio, advantage,
            unclipped, clipped, pg_loss, value, returns, unclipped_squared_error, squared_error, v_loss, loss, old_value,
            clipped_value, clipped_squared_error};
}

// What the statistics read of one sample's loss.
struct SampleValues {
    double log_ratio, ratio, pg_loss, v_loss, entropy, loss;
};

// Sample k's loss after the minibatch's pass, and its backward seeded with `weight`, by hand:
// sample_loss_naive's nodes from the outputs on, then their rules from the last node to the first,
// each skipped when its gradient is 0 as Tape::backward skips it. It leaves d loss / d outputs
// for backward_minibatch (and adds the policy's own parameters' gradients, a Gaussian's log std).
template <class Model>
SampleValues sample_loss_fast(Model& model, const Minibatch& batch, int k, const LossSettings& settings, const AdvantageScale& scale,
                              double weight) {
    using Policy = typename Model::Policy;
    const int row = batch.indices[k];
    const double clip = settings.clip_range;
    const double* outputs = model.actor_output(k);
    const double* action = batch.actions + row * Model::action_size;

    // Forward: the values of sample_loss_naive's nodes, in its order.
    const typename Policy::Terms policy = Policy::terms(outputs, model.params() + Model::own_offset, action);
    const double log_ratio = policy.log_prob - batch.old_log_probs[row];
    const double ratio = portable::exp(log_ratio);
    const double minus_advantage = -((batch.advantages[row] - scale.mean) / scale.std);
    const double unclipped = minus_advantage * ratio;
    const double clamped_ratio = std::min(std::max(ratio, 1.0 - clip), 1.0 + clip);
    const double clipped = minus_advantage * clamped_ratio;
    const double pg_loss = std::max(unclipped, clipped);

    const double value = model.value_output(k), returns = batch.returns[row], old_value = batch.old_values[row];
    const double error = value - returns;
    const double unclipped_squared_error = error * error;
    double squared_error = unclipped_squared_error, value_change = 0.0, clipped_error = 0.0;
    if (settings.clip_value_loss) {
        value_change = value - old_value;
        clipped_error = (std::min(std::max(value_change, -clip), clip) + old_value) - returns;
        squared_error = std::max(unclipped_squared_error, clipped_error * clipped_error);
    }
    const double v_loss = 0.5 * squared_error;
    const double loss = (pg_loss - settings.entropy_coef * policy.entropy) + settings.value_coef * v_loss;

    // Backward: loss = (pg_loss - entropy_coef * entropy) + value_coef * v_loss, seeded with `weight`.
    double grad_pg_loss = 0.0, grad_entropy = 0.0, grad_v_loss = 0.0;
    if (weight != 0.0) {
        grad_v_loss = weight * settings.value_coef;
        grad_pg_loss = weight;
        grad_entropy = -weight * settings.entropy_coef;
    }
    // The value term, down to d loss / d value.
    double& grad_value = model.value_output_grad(k);
    grad_value = 0.0;
    const double grad_squared_error = grad_v_loss * 0.5;
    double grad_unclipped_squared_error = settings.clip_value_loss ? 0.0 : grad_squared_error;
    if (settings.clip_value_loss && grad_squared_error != 0.0) {
        double grad_clipped_squared_error = 0.0;
        max_min_backward(unclipped_squared_error, clipped_error * clipped_error, squared_error, grad_squared_error,
                        grad_unclipped_squared_error, grad_clipped_squared_error);
        if (grad_clipped_squared_error != 0.0) {
            const double grad_clipped_error = 2.0 * grad_clipped_squared_error * clipped_error;
            if (grad_clipped_error != 0.0 && value_change >= -clip && value_change <= clip) grad_value += grad_clipped_error;
        }
    }
    if (grad_unclipped_squared_error != 0.0) {
        const double grad_error = 2.0 * grad_unclipped_squared_error * error;
        if (grad_error != 0.0) grad_value += grad_error;
    }
    // The policy term, down to d loss / d log_prob, then the policy's own backward.
    double grad_unclipped = 0.0, grad_clipped = 0.0, grad_ratio = 0.0, grad_log_ratio = 0.0;
    if (grad_pg_loss != 0.0) max_min_backward(unclipped, clipped, pg_loss, grad_pg_loss, grad_unclipped, grad_clipped);
    if (grad_clipped != 0.0) {
        const double grad_clamped_ratio = grad_clipped * minus_advantage;
        if (grad_clamped_ratio != 0.0 && ratio >= 1.0 - clip && ratio <= 1.0 + clip) grad_ratio += grad_clamped_ratio;
    }
    if (grad_unclipped != 0.0) grad_ratio += grad_unclipped * minus_advantage;
    if (grad_ratio != 0.0) grad_log_ratio = grad_ratio * ratio;
    Policy::terms_backward(policy, grad_log_ratio, grad_entropy, model.actor_output_grad(k), model.grads() + Model::own_offset);
    return {log_ratio, ratio, pg_loss, v_loss, policy.entropy, loss};
}

// Compute the loss of a minibatch and leave d loss / d parameter in the model's gradients.
template <class Model>
LossStats loss_and_gradients(Model& model, const Minibatch& batch, const LossSettings& settings) {
    Tape& tape = model.tape;
    std::fill(model.grads(), model.grads() + Model::num_params, 0.0);  // optimizer.zero_grad()
    const AdvantageScale scale = advantage_scale(batch, settings);
    const double weight = 1.0 / batch.size;
    // Both networks for the whole minibatch at once (section 5); each sample's loss starts at their outputs.
    if (settings.batched_layers) model.forward_minibatch(batch.observations, batch.indices, batch.size);
    LossStats stats;
    for (int k = 0; k < batch.size; ++k) {
        SampleValues s;
        if (settings.batched_layers) {
            s = sample_loss_fast(model, batch, k, settings, scale, weight);
        } else {
            tape.rewind();
            const SampleLoss on_tape = sample_loss_naive(model, batch, k, settings, scale);
            tape.backward(on_tape.loss, weight);
            s = {on_tape.log_ratio.value(), on_tape.ratio.value(), on_tape.pg_loss.value(), on_tape.v_loss.value(),
                 on_tape.policy.entropy.value(), on_tape.loss.value()};
        }
        stats.pg_loss += weight * s.pg_loss;
        stats.v_loss += weight * s.v_loss;
        stats.entropy += weight * s.entropy;
        stats.loss += weight * s.loss;
        stats.approx_kl += weight * ((s.ratio - 1.0) - s.log_ratio);  // the k3 estimator of KL
        stats.old_approx_kl -= weight * s.log_ratio;                   // the plain one, -log r
        stats.clipfrac += weight * (std::abs(s.ratio - 1.0) > settings.clip_range ? 1.0 : 0.0);
    }
    if (settings.batched_layers) model.backward_minibatch(batch.size);  // from the gradients at the outputs
    tape.rewind();
    return stats;
}

inline bool all_finite(const double* v, int n) {
    for (int i = 0; i < n; ++i)
        if (!std::isfinite(v[i])) return false;
    return true;
}

// Global gradient-norm clipping, as torch.nn.utils.clip_grad_norm_: if the L2 norm of all the
// gradients together exceeds max_norm, scale them all down by max_norm / (norm + 1e-6).
// Returns the norm before clipping. max_norm <= 0 means do not clip.
inline double clip_gradients(double* grads, int count, double max_norm) {
    double sum_sq = 0.0;
    for (int i = 0; i < count; ++i) sum_sq += grads[i] * grads[i];
    const double norm = std::sqrt(sum_sq);
    const double scale = max_norm / (norm + 1e-6);
    if (max_norm > 0.0 && scale < 1.0)
        for (int i = 0; i < count; ++i) grads[i] *= scale;
    return norm;
}

// =================================================================================================
// 10. Adam
// =================================================================================================
// torch.optim.Adam's update, with bias correction, exactly as PyTorch computes it:
//     m = b1 m + (1 - b1) g;   v = b2 v + (1 - b2) g^2;   t += 1
//     param -= (lr / (1 - b1^t)) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)
// `step` takes a learning rate for each of two ranges of parameters, [0, split) and
// [split, count), so the actor and the critic can learn at different rates (a best practice of
// the seed); with one rate for both it is the seed's single optimizer. The powers b^t
// are running products rather than std::pow, whose last bit varies between C libraries.

template <int NumParams>
struct Adam {
    static constexpr double beta1 = 0.9, beta2 = 0.999;
    double eps = 1e-5;
    // RLtools' Adam floors the corrected second moment before its square root:
    // sqrt(max(v / (1 - b2^t), eps_sqrt)). 0 (PyTorch) never floors (a square root is >= 0).
    double eps_sqrt = 0.0;
    long long t = 0;

    double beta1_to_t = 1.0, beta2_to_t = 1.0;  // b1^t and b2^t, one multiplication per step (no pow)
    std::array<double, NumParams> m{}, v{};

    void step(double* params, const double* grads, int split, double lr_first, double lr_second) {
        ++t;
        beta1_to_t *= beta1;
        beta2_to_t *= beta2;
        const double correction1 = 1.0 - beta1_to_t;
        const double correction2_sqrt = std::sqrt(1.0 - beta2_to_t);
        const double floor = std::sqrt(eps_sqrt);  // max(sqrt(x), sqrt(e)) = sqrt(max(x, e))
        update(params, grads, 0, split, lr_first / correction1, correction2_sqrt, floor);
        update(params, grads, split, NumParams, lr_second / correction1, correction2_sqrt, floor);
    }

private:
    void update(double* params, const double* grads, int begin, int end, double step_size, double correction2_sqrt,
                double floor) {
        // eps read once, before the loop: read in it, eps might change with each params[i] written
        // (for all a compiler knows), and clang then left the loop one parameter at a time.
        const double epsilon = eps;
        for (int i = begin; i < end; ++i) {
            m[i] = beta1 * m[i] + (1.0 - beta1) * grads[i];
            v[i] = beta2 * v[i] + (1.0 - beta2) * grads[i] * grads[i];
            params[i] -= step_size * m[i] / (std::max(std::sqrt(v[i]) / correction2_sqrt, floor) + epsilon);
        }
    }
};

// =================================================================================================
// 11. Environments: CartPole-v1 and Pendulum-v1, as Gymnasium computes them (Acrobot-v1: examples/acrobot.hpp)
// =================================================================================================
// The seed calls gym.make("CartPole-v1"). We carry the environments ourselves: here CartPole (two
// actions) and Pendulum (a continuous torque); Acrobot in a header of its own, as a reader's would
// be (tutorial chapter 9). Each has Gymnasium's constants, integrators and time limits, and its shape
// of API: `reset(seed)` gives the first observation, `step(action)` gives the observation, the
// reward and the two flags. The tests replay Gymnasium's own trajectories step by step against
// this code (tests/vectors/*.traj).
// The internal state is float64 as in Gymnasium; the observation Gymnasium returns is float32, so
// ours is rounded through float the same way.

// x rounded to the nearest float32, through a volatile float: g++ 12's SLP vectorizer (at -O2 and
// above) packs neighbouring double(float(x)) conversions into one vector and drops the rounding
// (seen here: the Pendulum's second and third observation kept every double bit at -O2, not at
// -O1), which made builds train differently. A volatile store and load must happen as written.
inline double to_float32(double x) {
    volatile float rounded = static_cast<float>(x);
    return rounded;
}

template <int ObsDim>
struct StepResult {
    std::array<double, ObsDim> observation;
    double reward;
    bool terminated;  // the task ended (the pole fell): no future reward
    bool truncated;   // the time limit cut the episode: the future is unknown, not zero
};

// How an environment draws itself for --replay (tools/ppo_tools.hpp makes the animation). The picture is
// still shapes plus moving parts; a part is a group of shapes drawn around its own origin, moved
// at every step by one number of svg_pose(): a "translate" slides it along x by that many pixels,
// a "rotate" turns it by that many degrees. SVG's y points down, so a positive angle is clockwise.
struct SvgPart {
    std::string name;        // the group's id: "cart", "pole", ...
    std::string type;        // "translate" (along x) or "rotate" (degrees, about the part's origin)
    double x, y;             // where its origin sits: on the picture, or on the part it rides on
    bool rides_on_previous;  // drawn inside the part before it (the pole rides on the cart)
    std::string shapes;      // SVG elements, in coordinates around the origin
};
struct SvgScene {
    int width, height;            // pixels; the top 48 are left for the title and the step counter
    std::string still;            // what never moves: the track, its ends
    std::vector<SvgPart> parts;   // in drawing order, one svg_pose() number each
};

struct CartPole {
    static constexpr const char* name = "CartPole-v1";
    static constexpr int obs_dim = 4;
    static constexpr int num_actions = 2;  // discrete: 0 pushes left, 1 pushes right
    static constexpr int max_episode_steps = 500;
    static constexpr double solved_return = 475.0;  // Gymnasium's reward_threshold
    static constexpr double gravity = 9.8, masscart = 1.0, masspole = 0.1;
    static constexpr double total_mass = masspole + masscart;
    static constexpr double length = 0.5;  // half the pole's length
    static constexpr double polemass_length = masspole * length;
    static constexpr double force_mag = 10.0, tau = 0.02;  // tau: seconds between steps
    static constexpr double theta_threshold_radians = 12 * 2 * pi / 360;
    static constexpr double x_threshold = 2.4;

    std::array<double, 4> state{};  // x, x_dot, theta, theta_dot
    int elapsed_steps = 0;
    Rng rng{0};

    std::array<double, 4> observation() const {
        std::array<double, 4> obs{};
        for (int i = 0; i < 4; ++i) obs[i] = to_float32(state[i]);
        return obs;
    }
    void set_state(const double* s) { std::copy(s, s + 4, state.begin()); }

    std::array<double, 4> reset(std::uint64_t seed) { rng = Rng(seed); return reset(); }
    std::array<double, 4> reset() {
        for (double& s : state) s = rng.uniform(-0.05, 0.05);
        elapsed_steps = 0;
        return observation();
    }

    // `action` is 0 (push left) or 1 (push right). Gymnasium's default integrator, explicit Euler:
    // every variable moves by its rate at the start of the step.
    StepResult<4> step(const double* action) {
        const double x = state[0], x_dot = state[1], theta = state[2], theta_dot = state[3];
        const double force = action[0] > 0.5 ? force_mag : -force_mag;
        const double costheta = portable::cos(theta), sintheta = portable::sin(theta);
        const double temp = (force + polemass_length * theta_dot * theta_dot * sintheta) / total_mass;
        const double thetaacc = (gravity * sintheta - costheta * temp) /
                                (length * (4.0 / 3.0 - masspole * costheta * costheta / total_mass));
        const double xacc = temp - polemass_length * thetaacc * costheta / total_mass;
        state = {x + tau * x_dot, x_dot + tau * xacc, theta + tau * theta_dot, theta_dot + tau * thetaacc};
        ++elapsed_steps;
        const bool terminated = state[0] < -x_threshold || state[0] > x_threshold ||
                                state[2] < -theta_threshold_radians || state[2] > theta_threshold_radians;
        return {observation(), 1.0, terminated, elapsed_steps >= max_episode_steps};
    }

    // The cart on its track, seen from the side, with the pole drawn from its top.
    std::string render() const {
        constexpr int width = 61, height = 11;
        std::array<std::string, height> rows;
        rows.fill(std::string(width, ' '));
        const int cart = int(std::lround((state[0] + x_threshold) / (2 * x_threshold) * (width - 1)));
        const int base = height - 2;
        for (int k = 1; k <= 8; ++k) {  // the pole, 8 rows long; columns are about half a row high
            const int col = cart + int(std::lround(2.0 * k * portable::sin(state[2])));
            const int row = base - int(std::lround(k * portable::cos(state[2])));
            if (row >= 0 && row < height && col >= 0 && col < width) rows[row][col] = 'o';
        }
        for (int c = cart - 3; c <= cart + 3; ++c)
            if (c >= 0 && c < width) rows[base][c] = '#';
        rows[height - 1] = std::string(width, '=');
        std::string out;
        for (const std::string& r : rows) out += r + "\n";
        char line[96];
        std::snprintf(line, sizeof line, "step %3d  x %+.2f  theta %+.1f deg\n", elapsed_steps, state[0],
                      state[2] * 180.0 / pi);
        return out + line;
    }

    // The same picture as SVG, for --replay: 100 pixels a metre, so the track's ends (x = +-2.4 m)
    // are 240 pixels either side of the middle and the pole (1 m) is 100 pixels long; Gymnasium's
    // cart is 50 x 30 with the axle a quarter of its height down from the top.
    static constexpr double seconds_per_step = tau;
    static constexpr double svg_pixels_per_meter = 100;
    static SvgScene svg_scene() {
        return {600, 240,
                "<line x1='0' y1='200' x2='600' y2='200' stroke='#000'/>"
                "<line x1='60' y1='185' x2='60' y2='215' stroke='#c00'/><line x1='540' y1='185' x2='540' y2='215' stroke='#c00'/>\n",
                {{"cart", "translate", 300, 200, false, "<rect x='-25' y='-30' width='50' height='30' fill='#333'/>"},
                 {"pole", "rotate", 0, -22, true,
                  "<rect x='-5' y='-100' width='10' height='100' fill='#ca9865'/><circle r='5' fill='#8184cb'/>"}}};
    }
    std::vector<double> svg_pose() const { return {state[0] * svg_pixels_per_meter, state[2] * 180.0 / pi}; }
};

struct Pendulum {
    static constexpr const char* name = "Pendulum-v1";
    static constexpr int obs_dim = 3;
    static constexpr int action_dim = 1;  // continuous: one torque, in [action_low, action_high]
    static constexpr int max_episode_steps = 200;
    // Gymnasium registers no reward_threshold for Pendulum-v1: -200 is this project's own bar, a
    // policy that swings up within about a second from a typical start and then holds the pendulum
    // up (a random policy scores about -1200).
    static constexpr double solved_return = -200.0;
    static constexpr double max_speed = 8.0, max_torque = 2.0, dt = 0.05;
    static constexpr double g = 10.0, m = 1.0, l = 1.0;
    static constexpr double action_low = -max_torque, action_high = max_torque;

    std::array<double, 2> state{};  // theta (not wrapped), theta_dot
    int elapsed_steps = 0;
    Rng rng{0};

    // Python's ((x + pi) % (2 pi)) - pi: the modulo is floored, so the result is in [-pi, pi).
    static double angle_normalize(double x) {
        double r = std::fmod(x + pi, 2 * pi);
        if (r < 0) r += 2 * pi;
        return r - pi;
    }
    std::array<double, 3> observation() const {
        return {to_float32(portable::cos(state[0])), to_float32(portable::sin(state[0])), to_float32(state[1])};
    }
    void set_state(const double* s) { std::copy(s, s + 2, state.begin()); }

    std::array<double, 3> reset(std::uint64_t seed) { rng = Rng(seed); return reset(); }
    std::array<double, 3> reset() {
        state = {rng.uniform(-pi, pi), rng.uniform(-1.0, 1.0)};
        elapsed_steps = 0;
        return observation();
    }

    // The reward is computed from the state before the step and the clipped torque.
    StepResult<3> step(const double* action) {
        const double th = state[0], thdot = state[1];
        const double u = std::clamp(action[0], -max_torque, max_torque);
        const double costs = angle_normalize(th) * angle_normalize(th) + 0.1 * thdot * thdot + 0.001 * (u * u);
        double newthdot = thdot + (3 * g / (2 * l) * portable::sin(th) + 3.0 / (m * l * l) * u) * dt;
        newthdot = std::clamp(newthdot, -max_speed, max_speed);
        state = {th + newthdot * dt, newthdot};
        ++elapsed_steps;
        return {observation(), -costs, false, elapsed_steps >= max_episode_steps};
    }

    // The pendulum from the front: pivot '+' in the middle, rod '.', bob 'O'; up is theta = 0.
    std::string render() const {
        constexpr int width = 41, height = 21;
        std::array<std::string, height> rows;
        rows.fill(std::string(width, ' '));
        const int cx = width / 2, cy = height / 2;
        for (int k = 1; k <= 8; ++k) {
            const int col = cx + int(std::lround(2.0 * k * portable::sin(state[0])));
            const int row = cy - int(std::lround(k * portable::cos(state[0])));
            rows[row][col] = (k == 8) ? 'O' : '.';
        }
        rows[cy][cx] = '+';
        std::string out;
        for (const std::string& r : rows) out += r + "\n";
        char line[96];
        std::snprintf(line, sizeof line, "step %3d  theta %+.1f deg  speed %+.2f\n", elapsed_steps,
                      angle_normalize(state[0]) * 180.0 / pi, state[1]);
        return out + line;
    }

    // The same picture as SVG, for --replay: the rod (1 m, 100 pixels) turns about the pivot,
    // upright at theta = 0 and clockwise for a positive theta, as render() draws it.
    static constexpr double seconds_per_step = dt;
    static SvgScene svg_scene() {
        return {320, 300, "",
                {{"rod", "rotate", 160, 175, false,
                  "<rect x='-10' y='-110' width='20' height='120' rx='10' fill='#cc4d4d'/><circle r='4' fill='#000'/>"}}};
    }
    std::vector<double> svg_pose() const { return {angle_normalize(state[0]) * 180.0 / pi}; }
};

// =================================================================================================
// 12. Normalization: running statistics of observations and returns
// =================================================================================================
// The seed's best practices: "normalize observations and rewards". Gymnasium's
// NormalizeObservation and NormalizeReward wrappers (which CleanRL uses for continuous control)
// keep a running mean and variance, updated with the parallel formula of Chan et al. that merges
// a batch's statistics into the running ones; with a batch of one it is Welford's update.
// Observations become (obs - mean) / sqrt(var + 1e-8), clipped. Rewards are divided by the running
// standard deviation of the discounted return, which keeps value targets near unit scale.
// The observation statistics are frozen at evaluation and saved in the checkpoint; the reward
// statistics matter only while training.

template <int Dim>
struct RunningMeanStd {
    std::array<double, Dim> mean{}, var{};
    double count = 1e-4;  // Gymnasium's initial count: the first sample dominates at once
    RunningMeanStd() { var.fill(1.0); }

    void update(const double* x) {
        const double total = count + 1.0;
        for (int i = 0; i < Dim; ++i) {
            const double delta = x[i] - mean[i];
            mean[i] += delta / total;
            // M2 of the union = M2_a + M2_b + delta^2 * n_a * n_b / n, with M2_b = 0 for one sample.
            var[i] = (var[i] * count + delta * delta * count / total) / total;
        }
        count = total;
    }
};

// Gymnasium's NormalizeReward, one running discounted return per environment:
//     G = gamma * G * (1 - terminated) + r,   r_scaled = r / sqrt(Var[G] + 1e-8)
// (only a termination resets G, as in Gymnasium), then clipped to +-clip as CleanRL does.
template <int NumEnvs>
struct RewardScaler {
    std::array<double, NumEnvs> discounted_return{};
    RunningMeanStd<1> return_stats;

    double scale(int env, double reward, bool terminated, double gamma, double clip) {
        double& g = discounted_return[env];
        g = g * gamma * (terminated ? 0.0 : 1.0) + reward;
        return_stats.update(&g);
        return std::clamp(reward / std::sqrt(return_stats.var[0] + 1e-8), -clip, clip);
    }
};

// =================================================================================================
// 13. Training
// =================================================================================================
// The seed's train() plays one episode, then updates on it. CleanRL's loop, which we follow,
// runs NumEnvs environments side by side for NumSteps steps (a rollout of a fixed size, episodes
// resetting as they end), computes advantages, then updates for several epochs of shuffled
// minibatches. (A configuration that cannot work is a compile error that says why: appendix B.)
//
// ---- the defaults: every constant, its meaning and where its value comes from --------------------
// A configuration (the Use block at the top; ppo_cartpole.cpp) derives from one of these two and
// lists only what it changes, then names its environment, its policy and its two networks.
// ppo::Defaults are CleanRL's ppo.py (its Args, for CartPole-v1), ppo::ContinuousDefaults its
// ppo_continuous_action.py (for MuJoCo); "ours" marks what CleanRL does not have. A preset derives
// from them, never from a program's configuration, so it stays its recipe whatever a learner edits.
struct Defaults {
    // ---- the rollout
    static constexpr long long total_steps = 500000;  // budget of environment steps, rounded up to whole rollouts
    static constexpr int num_envs = 4;                 // environments played side by side
    static constexpr int num_steps = 128;              // steps per environment per rollout (batch: num_envs x num_steps)
    static constexpr double gamma = 0.99;              // discount: how far ahead rewards count
    static constexpr double gae_lambda = 0.95;         // GAE's bias/variance knob (1: the seed's returns)
    static constexpr bool bootstrap_truncated = true;  // ours: a time limit bootstraps from V(where it cut);
                                                       // false: that step's advantage is 0 (RLtools). CleanRL: neither,
                                                       // it treats the cut as a termination
    // ---- the update
    static constexpr int update_epochs = 4;             // passes over each rollout
    static constexpr int num_minibatches = 4;           // minibatches per pass (they must divide the batch)
    static constexpr double clip_range = 0.2;           // epsilon: how far the ratio may move from 1
    static constexpr double entropy_coef = 0.01;        // weight of the entropy bonus (exploration)
    static constexpr double value_coef = 0.5;           // weight of the critic's loss
    static constexpr bool clip_value_loss = true;       // the critic's loss clipped around the old values
    static constexpr bool normalize_advantages = true;  // per minibatch: mean 0, std 1
    static constexpr bool advantage_std_unbiased = true;  // that std over n - 1, as torch.std (false: over n, RLtools)
    static constexpr double max_grad_norm = 0.5;        // global gradient-norm clip (0: off)
    static constexpr double target_kl = 0.0;            // stop an update's epochs past this KL (0: off, CleanRL's None)
    // ---- the optimizer: Adam
    static constexpr double learning_rate_actor = 2.5e-4;   // Adam's step for the actor (and its log std)
    static constexpr double learning_rate_critic = 2.5e-4;  // and for the critic (CleanRL: one rate for both)
    static constexpr bool anneal_lr = true;             // both fall linearly over the budget (never to 0: section 13)
    static constexpr double adam_eps = 1e-5;            // Adam's epsilon (PyTorch's default: 1e-8)
    static constexpr double adam_eps_sqrt = 0.0;        // ours: a floor under Adam's sqrt (RLtools: 1e-8; 0: none, PyTorch)
    // ---- initialization
    static constexpr bool orthogonal_init = true;          // CleanRL's orthogonal init, gain sqrt(2) (false: PyTorch's uniform)
    static constexpr double actor_last_layer_scale = 0.01; // the actor's output layer gain (a near-uniform first policy)
    static constexpr double critic_last_layer_scale = 1.0; // the critic's output layer gain
    // ---- normalization (CleanRL's ppo.py has none; its continuous version has both)
    static constexpr bool normalize_observations = false;  // running mean/std of observations (frozen at evaluation)
    static constexpr int obs_stats_warmup_rollouts = 0;    // ours: >0 freezes the statistics after that many rollouts (RLtools)
    static constexpr double obs_clip = 10.0;               // bound of a normalized observation
    static constexpr bool normalize_rewards = false;       // rewards divided by the std of the discounted return
    static constexpr double reward_clip = 10.0;            // bound of a scaled reward
    // ---- stopping and logging (ours: CleanRL trains the whole budget and logs to TensorBoard)
    static constexpr bool early_stop = false;          // stop once a periodic evaluation passes the threshold
    static constexpr int eval_every_updates = 5;       // how often that deterministic evaluation runs
    static constexpr int periodic_eval_episodes = 20;  // its episodes
    static constexpr int log_every_episodes = 50;      // a progress line every that many episodes (the seed's 50)
};

// CleanRL's ppo_continuous_action.py: what it sets otherwise, and the Gaussian policy's own two.
struct ContinuousDefaults : Defaults {
    static constexpr long long total_steps = 1000000;
    static constexpr int num_envs = 1, num_steps = 2048;
    static constexpr int update_epochs = 10, num_minibatches = 32;
    static constexpr double entropy_coef = 0.0;
    static constexpr double learning_rate_actor = 3e-4, learning_rate_critic = 3e-4;
    static constexpr double actor_last_layer_scale = 0.01;
    static constexpr bool normalize_observations = true, normalize_rewards = true;  // its wrappers
    static constexpr double initial_log_std = 0.0;     // the Gaussian's log std at the start (learned, one per dimension)
    static constexpr bool scale_actions = false;       // false: actions clipped to the bounds (ClipAction);
                                                       // ours: true acts in [-1, 1], stretched to the bounds (RLtools)
};

// A minibatch of the update, and where it stands: minibatch `in_epoch` of `per_epoch` in epoch
// `epoch` of update `update`, and `number` over the whole training (all from 1).
struct MinibatchPlace {
    const Minibatch& batch;
    const LossSettings& settings;
    long long update, number;
    int epoch, in_epoch, per_epoch;
};

// Where training stands when it calls TrainOptions::watch: update `update` is done, or, when
// `minibatch` is given, that minibatch's loss is about to be computed.
struct TrainingMoment {
    long long update;
    const MinibatchPlace* minibatch;  // null: after the update
};

struct TrainOptions {
    std::uint64_t seed = 1;
    long long total_steps = 0;       // the budget of environment steps
    bool early_stop = true;          // stop once a periodic evaluation is confidently past the threshold
    bool quiet = false;
    // Called after each update is logged and before each minibatch's loss: how the tools watch
    // training (--live-replay after an update, --graph before a minibatch). It must leave the agent
    // as it found it. (A function pointer, not std::function: <functional> costs every file that
    // includes this header a third of a second to compile.)
    void (*watch)(const TrainingMoment& now, void* context) = nullptr;
    void* watch_context = nullptr;
};

struct CurvePoint {
    long long env_steps;
    int episode;
    double episode_return;
};

struct EvaluationPoint {  // one periodic evaluation of the deterministic policy
    long long env_steps;
    long long update;
    double mean_return, std_return;
};

struct UpdateRecord {  // one update: what it was given and what it measured (--stats writes these)
    long long update, env_steps;
    double learning_rate_actor, learning_rate_critic;
    LossStats stats;           // the mean over every minibatch of the update
    double explained_variance; // of the critic on the rollout, before the update
    double grad_norm;          // the gradient's norm before clipping, mean over the minibatches
    double policy_std;         // the Gaussian's std after the update, mean over dimensions (0: categorical)
    double mean_value, mean_return;  // V(s) as stored in the rollout, and the GAE targets
};

struct TrainResult {
    long long env_steps = 0;
    long long updates = 0;
    int episodes = 0;
    double train_seconds = 0, rollout_seconds = 0, update_seconds = 0;
    long long update_samples = 0;   // samples through the loss: epochs x batch
    bool stopped_early = false;     // a periodic evaluation reached the threshold
    bool diverged = false;          // a loss or gradient was NaN or infinite
    std::vector<CurvePoint> curve;        // one point per finished episode
    std::vector<UpdateRecord> update_log;         // one per update
    std::vector<EvaluationPoint> evaluations;     // one per periodic evaluation
};

// The learning rates' factor at update `update` of `num_updates` (counted from 1). Annealed, it
// falls linearly from 1 at the first update to 1/num_updates at the last, as CleanRL's
// `frac = 1.0 - (iteration - 1.0) / num_iterations`; never 0, so the last update still learns.
inline double learning_rate_fraction(bool anneal, long long update, long long num_updates) {
    return anneal ? 1.0 - double(update - 1) / double(num_updates) : 1.0;
}

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

template <class Config, class = void> struct has_model_parts : std::false_type {};
template <class Config>
struct has_model_parts<Config, std::void_t<typename Config::Policy, typename Config::Actor, typename Config::Critic>> : std::true_type {};

// A configuration's model is ModelOf<Config>, ActorCritic<Policy, Actor, Critic> (appendix B).
template <class Config, bool> struct ModelParts;
template <class Config>
using ModelOf = typename ModelParts<Config, has_model_parts<Config>::value>::type;

// What the trainer is compiled for: the model, the environment and the rollout's size, which set
// every array's size. The rest of a configuration is read at run time, from Hyperparameters: one
// compiled trainer serves every configuration of a shape (the Makefile compiles the programs'
// shapes once: examples/prebuilt/), so a changed learning rate recompiles almost nothing.
template <class ModelT, class EnvT, int NumEnvs, int NumSteps>
struct Shape {
    using Model = ModelT;
    using Env = EnvT;
    static constexpr int num_envs = NumEnvs, num_steps = NumSteps;
};
template <class Config>
using ShapeOf = Shape<ModelOf<Config>, typename Config::Env, Config::num_envs, Config::num_steps>;

// A configuration's constants as values, one field for each constant of ppo::Defaults (and the
// Gaussian's two), with the same names and meanings: what the trainer reads at run time. The
// loss's own (clip_range, the two coefficients, the clipped value loss, the advantages'
// normalization) are its LossSettings part (section 9), which the loss is handed as it is.
struct Hyperparameters : LossSettings {
    long long total_steps;
    double gamma, gae_lambda;
    bool bootstrap_truncated;
    int update_epochs, num_minibatches;
    double max_grad_norm, target_kl;
    double learning_rate_actor, learning_rate_critic;
    bool anneal_lr;
    double adam_eps, adam_eps_sqrt;
    bool orthogonal_init;
    double actor_last_layer_scale, critic_last_layer_scale;
    bool normalize_observations;
    int obs_stats_warmup_rollouts;
    double obs_clip;
    bool normalize_rewards;
    double reward_clip;
    bool early_stop;
    int eval_every_updates, periodic_eval_episodes, log_every_episodes;
    double initial_log_std;  // a Gaussian policy's (0 for a categorical one)
    bool scale_actions;      // the same
};
template <class Config> constexpr Hyperparameters hyperparameters();  // Config's, checked (appendix B)
inline const char* hyperparameter_problem(const Hyperparameters& h, int batch_size);  // the same checks, at run time

// The agent of one shape: the model, the observation statistics, and the hyperparameters it was
// made with (the trainer reads them from here). What is saved, loaded and evaluated.
template <class S>
struct Agent {
    using Model = typename S::Model;
    using Env = typename S::Env;
    using Policy = typename Model::Policy;
    static constexpr int obs_dim = Model::obs_dim;
    static constexpr int batch_size = S::num_envs * S::num_steps;

    Hyperparameters hyper;
    Model model;
    RunningMeanStd<obs_dim> obs_stats;
    bool stats_frozen = false;

    explicit Agent(const Hyperparameters& h) : hyper(h) {}  // the weights at 0 (for load_agent)
    Agent(const Hyperparameters& h, std::uint64_t seed) : hyper(h) {
        Rng rng(seed);
        model.initialize(rng, h.actor_last_layer_scale, h.critic_last_layer_scale, h.initial_log_std, h.orthogonal_init);
    }

    // What the networks see: the observation, normalized if the configuration says so.
    std::array<double, obs_dim> prepare(const std::array<double, obs_dim>& raw, bool update) {
        if (!hyper.normalize_observations) return raw;
        if (update && !stats_frozen) obs_stats.update(raw.data());
        std::array<double, obs_dim> out{};
        for (int i = 0; i < obs_dim; ++i) {
            const double z = (raw[i] - obs_stats.mean[i]) / std::sqrt(obs_stats.var[i] + 1e-8);
            out[i] = std::clamp(z, -hyper.obs_clip, hyper.obs_clip);
        }
        return out;
    }

    // The action the environment gets: a discrete index as it is; a continuous one clipped to the
    // bounds, or with `scale_actions` clipped to [-1, 1] and stretched to them (RLtools' way: the
    // first std is then the same share of every range). Memory keeps the sampled, unclipped action,
    // the one its log-probability is of.
    std::array<double, Model::action_size> env_action(const double* action) const {
        std::array<double, Model::action_size> out{};
        for (int j = 0; j < Model::action_size; ++j) {
            if constexpr (Policy::discrete) {
                out[j] = action[j];
            } else if (hyper.scale_actions) {
                const double unit = std::clamp(action[j], -1.0, 1.0);
                out[j] = Env::action_low + (unit + 1.0) * 0.5 * (Env::action_high - Env::action_low);
            } else {
                out[j] = std::clamp(action[j], Env::action_low, Env::action_high);
            }
        }
        return out;
    }
};

template <class S>
class Trainer {
public:
    using A = Agent<S>;
    using Model = typename A::Model;
    using Env = typename A::Env;
    using Policy = typename A::Policy;
    // CleanRL's num_envs and num_steps, the shape's (llm.c names its B and T the same way).
    static constexpr int N = S::num_envs, T = S::num_steps;
    static constexpr int obs_dim = A::obs_dim, action_size = Model::action_size;

    A& agent;
    const Hyperparameters& h;  // the agent's
    const int minibatch_size;  // batch_size / h.num_minibatches
    Memory<Model, N, T> memory;
    Adam<Model::num_params> adam;
    std::array<Env, N> envs;
    std::array<std::array<double, obs_dim>, N> obs{};  // the networks' view of each env's observation
    std::array<double, N> episode_return{};
    RewardScaler<N> reward_scaler;
    std::array<int, A::batch_size> indices{};
    std::array<double, Model::num_params> last_good_params{};
    std::array<double, Model::num_params> reference_grads{};  // check_the_two_losses_agree's
    Rng rng;

    // The seeds of everything random here derive from the run's seed, each in its own way, so that
    // no two streams coincide: the trainer's generator (sampling, shuffling) from seed times an odd
    // 64-bit constant (a multiplier of Marsaglia's xorshift* generator: any odd one would do), and
    // environment e's episodes from seed * 1000 + e (distinct for up to 1000 environments).
    explicit Trainer(A& agent_, std::uint64_t seed)
        : agent(agent_), h(agent_.hyper), minibatch_size(A::batch_size / agent_.hyper.num_minibatches),
          rng(seed * 0x2545F4914F6CDD1DULL + 7) {
        adam.eps = h.adam_eps;
        adam.eps_sqrt = h.adam_eps_sqrt;
        agent.model.reserve_minibatch(minibatch_size);
        std::copy(agent.model.params(), agent.model.params() + Model::num_params, last_good_params.begin());
        for (int e = 0; e < N; ++e) {
            const auto first = envs[e].reset(seed * 1000 + std::uint64_t(e));
            // A warm-up (below) plays on the raw observations; otherwise they are normalized now.
            obs[e] = h.obs_stats_warmup_rollouts > 0 ? first : agent.prepare(first, true);
        }
    }

    // CleanRL's loop: a rollout, its advantages, an update; then logging and, every few updates,
    // an evaluation that may end training. Each step is one function: the rollout, the advantages
    // and the update below, in this order; the evaluation in section 14, the rest in appendix C.
    TrainResult train(const TrainOptions& options) {
        TrainResult result;
        const long long num_updates = std::max<long long>(1, (options.total_steps + A::batch_size - 1) / A::batch_size);
        reserve_logs(result, num_updates);
        const Clock::time_point start = Clock::now();
        warm_up_observation_statistics();
        for (long long update = 1; update <= num_updates; ++update) {
            collect_rollout(result);
            const Clock::time_point update_start = Clock::now();
            compute_rollout_advantages();
            const UpdateOutcome outcome = update_networks(learning_rate_fraction(h.anneal_lr, update, num_updates), update, options);
            record_update(result, update, outcome, update_start);
            if (outcome.diverged) { keep_last_good_agent(result, outcome.what); break; }
            if (!options.quiet) log_progress(result);
            if (options.watch) options.watch({update, nullptr}, options.watch_context);
            if (options.early_stop && update % h.eval_every_updates == 0 && periodic_evaluation_passes(result, options)) {
                result.stopped_early = true;
                break;
            }
        }
        check_final_agent(result);
        result.train_seconds = seconds_since(start);
        return result;
    }

private:
    struct UpdateOutcome {
        LossStats last;   // the last minibatch's (target_kl looks at it, as CleanRL does)
        LossStats mean;   // the mean over every minibatch: what is logged
        double grad_norm = 0;  // mean over the minibatches, before clipping
        double learning_rate_actor = 0, learning_rate_critic = 0;
        long long samples = 0;
        bool diverged = false;
        const char* what = "";
    };
    int episodes_logged = 0;
    long long minibatches_trained = 0;
    double recent_sum = 0;  // the sum of `recent`: the last 100 episodes' returns
    std::array<double, 100> recent{};

    // Defined where they are explained: periodic_evaluation_passes in section 14, the rest in appendix C.
    void warm_up_observation_statistics();
    bool guarded_step(UpdateOutcome& outcome, double grad_norm);
    void check_the_two_losses_agree(const Minibatch& batch, const LossSettings& settings);
    void keep_last_good_agent(TrainResult& result, const char* what);
    void check_final_agent(TrainResult& result);
    bool periodic_evaluation_passes(TrainResult& result, const TrainOptions& options);
    void reserve_logs(TrainResult& result, long long num_updates) const;
    void record_episode(TrainResult& result, int e, long long env_steps);
    static void add_to_mean(UpdateOutcome& o, double grad_norm, int n);
    void record_update(TrainResult& result, long long update, const UpdateOutcome& outcome, Clock::time_point update_start);
    double explained_variance() const;
    void log_progress(const TrainResult& result);

    // ---- the rollout: play NumSteps steps in each environment ----------------------------------
    void collect_rollout(TrainResult& result) {
        const Clock::time_point rollout_start = Clock::now();
        for (int t = 0; t < T; ++t) {
            for (int e = 0; e < N; ++e) {
                const int slot = memory.slot(e, t);
                double* action = &memory.actions[slot * action_size];
                std::copy(obs[e].begin(), obs[e].end(), &memory.observations[slot * obs_dim]);
                const ActionChoice choice = select_action(agent.model, obs[e].data(), rng, action);
                memory.log_probs[slot] = choice.log_prob;
                memory.values[slot] = choice.value;

                const auto to_env = agent.env_action(action);
                const StepResult<obs_dim> step = envs[e].step(to_env.data());
                episode_return[e] += step.reward;
                memory.rewards[slot] = h.normalize_rewards
                    ? reward_scaler.scale(e, step.reward, step.terminated, h.gamma, h.reward_clip)
                    : step.reward;
                memory.terminated[slot] = step.terminated;
                memory.truncated[slot] = step.truncated && !step.terminated;
                memory.bootstrap_values[slot] = 0.0;
                obs[e] = agent.prepare(step.observation, true);
                if (!(step.terminated || step.truncated)) continue;

                // The episode ended. A time limit bootstraps from the value of where it was cut.
                if (memory.truncated[slot] && h.bootstrap_truncated)
                    memory.bootstrap_values[slot] = agent.model.value(obs[e].data());
                record_episode(result, e, result.env_steps + (t + 1) * N);
                obs[e] = agent.prepare(envs[e].reset(), true);
            }
        }
        result.env_steps += A::batch_size;
        for (int e = 0; e < N; ++e) memory.last_values[e] = agent.model.value(obs[e].data());
        result.rollout_seconds += seconds_since(rollout_start);
    }

    // ---- advantages: GAE over each environment's steps (section 8) -----------------------------
    void compute_rollout_advantages() {
        for (int e = 0; e < N; ++e) {
            const int s = memory.slot(e, 0);
            compute_advantages(T, &memory.rewards[s], &memory.values[s], &memory.terminated[s],
                               &memory.truncated[s], &memory.bootstrap_values[s],
                               memory.last_values[e], h.gamma, h.gae_lambda,
                               &memory.advantages[s], &memory.returns[s], h.bootstrap_truncated);
        }
    }

    // ---- the update: epochs of shuffled minibatches, CleanRL's inner loop ----------------------
    // CleanRL's `loss.backward(); clip_grad_norm_(...); optimizer.step()` for each minibatch of
    // each epoch, stopping the epochs early when target_kl is set and exceeded.
    UpdateOutcome update_networks(double lr_fraction, long long update, const TrainOptions& options) {
        UpdateOutcome outcome;
        int minibatches = 0;
        outcome.learning_rate_actor = lr_fraction * h.learning_rate_actor;
        outcome.learning_rate_critic = lr_fraction * h.learning_rate_critic;
        const LossSettings& settings = h;  // the loss's part of the hyperparameters
        for (int i = 0; i < A::batch_size; ++i) indices[i] = i;
        for (int epoch = 0; epoch < h.update_epochs; ++epoch) {
            for (int i = A::batch_size - 1; i > 0; --i) std::swap(indices[i], indices[rng.below(i + 1)]);
            for (int start = 0; start < A::batch_size; start += minibatch_size) {
                ++minibatches_trained;
                if (options.watch) {
                    const MinibatchPlace place{minibatch(start), settings, update, minibatches_trained, epoch + 1,
                                               start / minibatch_size + 1, h.num_minibatches};
                    options.watch({update, &place}, options.watch_context);
                }
                if (minibatches_trained == 1) check_the_two_losses_agree(minibatch(start), settings);
                outcome.last = loss_and_gradients(agent.model, minibatch(start), settings);  // loss.backward()
                outcome.samples += minibatch_size;
                const double norm = clip_gradients(agent.model.grads(), Model::num_params, h.max_grad_norm);
                add_to_mean(outcome, norm, ++minibatches);
                if (!guarded_step(outcome, norm)) return outcome;  // optimizer.step(), unless it would diverge
            }
            if (h.target_kl > 0.0 && outcome.last.approx_kl > h.target_kl) break;
        }
        return outcome;
    }

    Minibatch minibatch(int start) const {
        Minibatch batch;
        batch.size = minibatch_size;
        batch.indices = &indices[start];
        batch.observations = memory.observations.data();
        batch.actions = memory.actions.data();
        batch.old_log_probs = memory.log_probs.data();
        batch.advantages = memory.advantages.data();
        batch.returns = memory.returns.data();
        batch.old_values = memory.values.data();
        return batch;
    }
};

// =================================================================================================
// 14. Evaluation and rendering
// =================================================================================================
// The seed's evaluate_agent: no learning, the most likely action (argmax; the mean for a
// Gaussian), one fresh episode after another. It needs no tape at all, only the plain forward.
// With `render`, the first episode is drawn in the terminal; with `first`, it is kept for --replay.

struct EvalResult {
    double mean = 0, std = 0;
};

// One evaluation episode as it was played, kept for --replay (tools/ppo_tools.hpp): the environment after
// each step (what --render draws then) and the return so far.
template <class Env>
struct PlayedEpisode {
    std::vector<Env> after_step;
    std::vector<double> returns;
};

// The final evaluation's first seed (episode k uses this + k): a large prime times seed + 1, far
// above every seed that training and the periodic evaluations use.
inline std::uint64_t final_evaluation_seed(std::uint64_t seed) { return 1000000007ULL * (seed + 1); }
// The first seed of the periodic evaluation after `update` (episode k uses this + k): fresh starts
// for each evaluation, never those of training: seed and update mixed by two primes (7919, 104729:
// the 1000th and 10000th), so no two evaluations share a start (tests/training_test.cpp checks it).
inline std::uint64_t periodic_evaluation_seed(std::uint64_t seed, long long update) {
    return seed * 7919 + std::uint64_t(update) * 104729;
}

// Early stopping: an evaluation must be past the threshold by two standard errors. The first
// evaluation to cross it is often a lucky one, and fresh episodes score lower.
inline bool passes_threshold(const EvalResult& evaluation, int episodes, double solved_return) {
    const double standard_error = evaluation.std / std::sqrt(double(episodes));
    return evaluation.mean - 2.0 * standard_error >= solved_return;
}

// On a terminal, each frame replaces the last (clear the screen, cursor home) at about 50 frames a
// second; into a file or a pipe, the frames follow one another, without escape codes or waiting.
inline void draw_frame(const std::string& picture, double total) {
#ifdef PPO_HAVE_POSIX
    const bool terminal = isatty(fileno(stdout)) != 0;
    std::printf("%s%s  return %.1f\n", terminal ? "\033[H\033[2J" : "\n", picture.c_str(), total);
    if (!terminal) return;
    std::fflush(stdout);
    usleep(20000);
#else
    std::printf("\n%s  return %.1f\n", picture.c_str(), total);
#endif
}

template <class S>
EvalResult evaluate(Agent<S>& agent, int episodes, std::uint64_t seed, bool render = false,
                    PlayedEpisode<typename S::Env>* first = nullptr) {
    using A = Agent<S>;
    typename A::Env env;
    const bool was_frozen = agent.stats_frozen;
    agent.stats_frozen = true;
    double sum = 0, sum_sq = 0;
    for (int episode = 0; episode < episodes; ++episode) {
        auto obs = agent.prepare(env.reset(seed + std::uint64_t(episode)), false);
        double total = 0;
        for (;;) {
            std::array<double, A::Model::action_size> action{};
            deterministic_action(agent.model, obs.data(), action.data());
            const auto to_env = agent.env_action(action.data());
            const auto step = env.step(to_env.data());
            total += step.reward;
            obs = agent.prepare(step.observation, false);
            if (render && episode == 0) draw_frame(env.render(), total);
            if (first && episode == 0) {
                first->after_step.push_back(env);
                first->returns.push_back(total);
            }
            if (step.terminated || step.truncated) break;
        }
        sum += total;
        sum_sq += total * total;
    }
    agent.stats_frozen = was_frozen;
    EvalResult result;
    result.mean = sum / episodes;
    result.std = std::sqrt(std::max(0.0, sum_sq / episodes - result.mean * result.mean));  // np.std: ddof 0
    return result;
}

// The periodic evaluation, every eval_every_updates updates of training: the same evaluation on
// fresh episodes, which may end training (passes_threshold, above).
template <class S>
bool Trainer<S>::periodic_evaluation_passes(TrainResult& result, const TrainOptions& options) {
    const long long update = result.updates;
    const EvalResult check = evaluate(agent, h.periodic_eval_episodes, periodic_evaluation_seed(options.seed, update));
    EvaluationPoint point;
    point.env_steps = result.env_steps;
    point.update = update;
    point.mean_return = check.mean;
    point.std_return = check.std;
    result.evaluations.push_back(point);
    if (!options.quiet) std::printf("    update %lld: evaluation over %d episodes, mean return %.1f\n", update, h.periodic_eval_episodes, check.mean);
    return passes_threshold(check, h.periodic_eval_episodes, Env::solved_return);
}

// #################################################################################################

// ---- the whole run: what `make run` does ----------------------------------------------------------
// The seed's main(): train, save, load, evaluate. run() does each as its options say, and ends
// with one line of key=value tokens that scripts (and `make bench`) read. The programs read these
// options, and more, from the command line: tools/ppo_tools.hpp (its parse_options), whose Outputs
// add the pictures and files a run can write besides the checkpoint (the curve, the dashboard, the
// replays, --graph), at the points marked `outputs.` below. ppo.hpp alone writes none of them.

struct RunOptions {
    std::uint64_t seed = 1;
    long long steps = -1;  // -1: the configuration's budget
    int eval_episodes = 100;
    bool render = false, quiet = false, early_stop = true;
    std::string save_path, load_path;  // empty: no saving, and training rather than loading
};

// What a load says (appendix A): Ok, or which check failed and why.
enum class LoadStatus { Ok, Missing, Truncated, NotACheckpoint, WrongVersion, Corrupted, OtherSizes };

struct LoadResult {
    LoadStatus status = LoadStatus::Ok;
    std::string message;
};

// How a file is written: appendix A's write_file_plainly, or the tools' write_file.
using WriteFile = std::string (*)(const std::string& path, const void* data, std::size_t size, bool keep_if_not_renamed);
inline std::string write_file_plainly(const std::string& path, const void* data, std::size_t size, bool keep_if_not_renamed);

// A run's outputs besides the checkpoint and the result line: none (tools/ppo_tools.hpp's Outputs
// have the same members, and do something in each).
template <class S>
struct NoOutputs {
    using Options = RunOptions;
    static constexpr WriteFile write_file = write_file_plainly;
    NoOutputs(const RunOptions&, Agent<S>&) {}
    int refusal() const { return 0; }              // before anything: not 0 is the exit code
    void watch(TrainOptions&) {}                   // sets TrainOptions::watch
    bool after_training(const TrainResult&) { return true; }      // after training or loading, and saving
    PlayedEpisode<typename S::Env>* first_episode() { return nullptr; }  // where the evaluation keeps its first
    bool after_evaluation(const EvalResult&) { return true; }
};

// Prints an error, if there is one; returns whether there was none.
inline bool report_error(const std::string& error) {
    if (!error.empty()) std::fprintf(stderr, "error: %s\n", error.c_str());
    return error.empty();
}

// Train (or load), save, evaluate, and print the result line. Returns the exit code. Compiled once
// per shape (Shape, section 13); `run` below is what a program calls.
template <class S, template <class> class Outputs = NoOutputs>
int run_shape(const Hyperparameters& hyper, const typename Outputs<S>::Options& options) {
    using A = Agent<S>;
    using Env = typename A::Env;
    if (const char* why = hyperparameter_problem(hyper, A::batch_size)) { std::fprintf(stderr, "error: %s\n", why); return 2; }
    auto agent = std::make_unique<A>(hyper, options.seed);  // large (the tape, the buffers): heap, once
    Outputs<S> outputs(options, *agent);
    if (const int refused = outputs.refusal()) return refused;
    TrainResult result;
    if (!options.load_path.empty()) {
        const LoadResult loaded = load_agent(*agent, options.load_path);
        if (loaded.status != LoadStatus::Ok) { std::fprintf(stderr, "error: %s\n", loaded.message.c_str()); return 1; }
        if (!options.quiet) std::printf("loaded %s\n", options.load_path.c_str());
    } else {
        TrainOptions train_options;
        train_options.seed = options.seed;
        train_options.total_steps = options.steps > 0 ? options.steps : hyper.total_steps;
        train_options.early_stop = options.early_stop && hyper.early_stop;
        train_options.quiet = options.quiet;
        outputs.watch(train_options);
        auto trainer = std::make_unique<Trainer<S>>(*agent, options.seed);
        result = trainer->train(train_options);
        if (!options.quiet && result.env_steps > train_options.total_steps)
            std::printf("the budget of %lld steps was rounded up to whole rollouts (%d environments x %d steps): %lld steps\n",
                        train_options.total_steps, S::num_envs, S::num_steps, result.env_steps);
        if (!options.quiet)
            std::printf("trained %lld steps in %lld updates, %.2f s (rollout %.2f s, update %.2f s)%s\n", result.env_steps,
                        result.updates, result.train_seconds, result.rollout_seconds, result.update_seconds,
                        result.stopped_early ? ", stopped early: an evaluation passed the threshold by two standard errors" : "");
    }
    bool ok = true;
    if (!options.save_path.empty()) ok = report_error(save_agent(*agent, options.save_path, Outputs<S>::write_file)) && ok;
    ok = outputs.after_training(result) && ok;

    const EvalResult eval = evaluate(*agent, options.eval_episodes, final_evaluation_seed(options.seed), options.render,
                                     outputs.first_episode());
    ok = outputs.after_evaluation(eval) && ok;
    const double per_step_us = result.env_steps ? 1e6 * result.rollout_seconds / double(result.env_steps) : 0.0;
    const double per_sample_us = result.update_samples ? 1e6 * result.update_seconds / double(result.update_samples) : 0.0;
    std::printf("result env=%s seed=%llu env_steps=%lld updates=%lld train_seconds=%.2f solved=%d eval_episodes=%d eval_mean=%.1f eval_std=%.1f"
                " rollout_us_per_step=%.3f update_us_per_sample=%.3f flop_per_step=%lld flop_per_sample=%lld\n",
                Env::name, (unsigned long long)options.seed, result.env_steps, result.updates, result.train_seconds,
                eval.mean >= Env::solved_return ? 1 : 0, options.eval_episodes, eval.mean, eval.std, per_step_us, per_sample_us,
                A::Model::forward_flop, A::Model::update_flop);
    // A result that could not be written (standard output full or closed) is a failure too.
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
        std::fprintf(stderr, "error: writing the output failed: %s\n", std::strerror(errno));
        return 1;
    }
    if (result.diverged) return 1;
    return ok ? 0 : 1;
}

// A configuration's run: its checks, then its shape's run with its constants.
template <class Config>
int run(const RunOptions& options) {
    return run_shape<ShapeOf<Config>>(hyperparameters<Config>(), options);
}

// THE PPO ENDS HERE. What follows is what it needs: each appendix is a piece that sections 1-14
// declared where they use it, and says in its first lines why it exists.
// #################################################################################################

// =================================================================================================
// Appendix A. Saving and loading
// =================================================================================================
// torch.save(state_dict) writes the weights; we write them with what is needed to refuse a wrong
// file rather than run with garbage:
//     "PPOCKPT\0"  magic number          uint32  format version
//     uint32 count, then count uint32s   the shape: policy kind, sizes, widths, activations
//     doubles                            parameters, then the observation statistics
//     uint64                             FNV-1a checksum of every byte before it
// A save is whole or not at all: a temporary renamed over PATH (write_file_plainly, below).

constexpr char checkpoint_magic[8] = {'P', 'P', 'O', 'C', 'K', 'P', 'T', '\0'};
constexpr std::uint32_t checkpoint_version = 2;  // 2: weights stored W[in][out]

// The layout's size in bytes, the statistics being the observations' mean, variance and count.
// save_agent writes exactly this many bytes; load_agent reads no more and expects no fewer.
inline std::size_t checkpoint_bytes(std::size_t shape_count, std::size_t num_params, std::size_t obs_dim) {
    return 8 + 4 + 4 + 4 * shape_count + 8 * (num_params + 2 * obs_dim + 1) + 8;
}

inline std::uint64_t fnv1a(const unsigned char* data, std::size_t n) {
    std::uint64_t h = 1469598103934665603ULL;
    for (std::size_t i = 0; i < n; ++i) h = (h ^ data[i]) * 1099511628211ULL;
    return h;
}

template <class Net>
void describe_net(std::vector<std::uint32_t>& shape) {
    shape.push_back(std::uint32_t(Net::num_layers));
    for (int w : Net::widths) shape.push_back(std::uint32_t(w));
    shape.push_back(std::uint32_t(Net::activation));
}

template <class Model>
std::vector<std::uint32_t> checkpoint_shape() {
    std::vector<std::uint32_t> shape{std::uint32_t(Model::Policy::discrete ? 0 : 1), std::uint32_t(Model::obs_dim),
                                     std::uint32_t(Model::action_size), std::uint32_t(Model::num_params)};
    describe_net<typename Model::Actor>(shape);
    describe_net<typename Model::Critic>(shape);
    return shape;
}

inline std::string shape_text(const std::vector<std::uint32_t>& shape) {
    std::string s;
    for (std::uint32_t v : shape) s += (s.empty() ? "" : " ") + std::to_string(v);
    return s;
}

template <class T>
void append_bytes(std::vector<unsigned char>& out, const T* data, std::size_t count) {
    const auto* p = reinterpret_cast<const unsigned char*>(data);
    out.insert(out.end(), p, p + sizeof(T) * count);
}

// What a checkpoint holds, as plain numbers: the same for every configuration.
struct CheckpointContents {
    std::vector<std::uint32_t> shape;  // checkpoint_shape<Model>()
    std::vector<double> params;        // num_params
    std::vector<double> obs_mean, obs_var;  // obs_dim each
    double obs_count = 0;
};

// The bytes of a checkpoint, in the layout above.
inline std::vector<unsigned char> checkpoint_file_bytes(const CheckpointContents& c) {
    std::vector<unsigned char> bytes;
    bytes.reserve(checkpoint_bytes(c.shape.size(), c.params.size(), c.obs_mean.size()));
    append_bytes(bytes, checkpoint_magic, 8);
    append_bytes(bytes, &checkpoint_version, 1);
    const std::uint32_t count = std::uint32_t(c.shape.size());
    append_bytes(bytes, &count, 1);
    append_bytes(bytes, c.shape.data(), c.shape.size());
    append_bytes(bytes, c.params.data(), c.params.size());
    append_bytes(bytes, c.obs_mean.data(), c.obs_mean.size());
    append_bytes(bytes, c.obs_var.data(), c.obs_var.size());
    append_bytes(bytes, &c.obs_count, 1);
    const std::uint64_t checksum = fnv1a(bytes.data(), bytes.size());
    append_bytes(bytes, &checksum, 1);
    return bytes;
}

// How a file is written: whole or not at all. The bytes go to a temporary of this write's own,
// PATH.tmp-<16 hex digits>, created exclusively ("x": never a file already there, nor a link
// planted at the name), which is then renamed over PATH: rename is atomic, so a crash leaves the
// old file or the new one, never half of one. A PATH that exists and is not a regular file (a
// device such as /dev/null, a folder, a link) is never replaced. Returns an empty string on
// success, else what went wrong. The programs write with tools/ppo_tools.hpp's write_file, which
// adds what a shared machine needs (a lock, fsync, the mode kept, leftovers removed, a trained
// agent kept when the rename fails).
// (Declared with run, which uses it.)
inline std::string write_file_plainly(const std::string& path, const void* data, std::size_t size, bool) {
#ifdef PPO_HAVE_POSIX
    struct stat info {};
    if (lstat(path.c_str(), &info) == 0 && !S_ISREG(info.st_mode))
        return path + " exists and is not a regular file (a device, a folder, a link or a pipe): it is not replaced";
#endif
    Rng rng(std::uint64_t(std::chrono::steady_clock::now().time_since_epoch().count()));
    std::string temporary;
    std::FILE* file = nullptr;
    for (int attempt = 0; attempt < 16 && !file; ++attempt) {
        char digits[17];
        std::snprintf(digits, sizeof digits, "%016llx", (unsigned long long)rng.next());
        temporary = path + ".tmp-" + digits;
        file = std::fopen(temporary.c_str(), "wbx");
        if (!file && errno != EEXIST) break;
    }
    if (!file) return "cannot write " + temporary + ": " + std::strerror(errno);
    const bool written = std::fwrite(data, 1, size, file) == size && std::fflush(file) == 0;
    if (std::fclose(file) != 0 || !written) {
        std::remove(temporary.c_str());
        return "writing " + temporary + " failed";
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        std::remove(temporary.c_str());
        return "cannot rename " + temporary + " to " + path + ": " + why;
    }
    return "";
}

template <class S>
std::string save_agent(const Agent<S>& agent, const std::string& path, WriteFile write = write_file_plainly) {
    using Model = typename S::Model;
    CheckpointContents contents{checkpoint_shape<Model>(), std::vector<double>(agent.model.params(), agent.model.params() + Model::num_params),
                                std::vector<double>(agent.obs_stats.mean.begin(), agent.obs_stats.mean.end()),
                                std::vector<double>(agent.obs_stats.var.begin(), agent.obs_stats.var.end()), agent.obs_stats.count};
    const std::vector<unsigned char> bytes = checkpoint_file_bytes(contents);
    return write(path, bytes.data(), bytes.size(), true);  // a trained agent: kept if the rename fails
}

// Reads PATH into `out` if it is a checkpoint of the shape `mine` (with that many parameters and
// observations); `out` is written only if every check passes.
inline LoadResult load_checkpoint(const std::string& path, const std::vector<std::uint32_t>& mine, std::size_t own_params,
                                    std::size_t own_obs_dim, CheckpointContents& out) {
    auto fail = [&](LoadStatus status, const std::string& why) { return LoadResult{status, path + ": " + why}; };
    // Only a regular file of a plausible size is read: a device (/dev/zero) could be endless, a pipe
    // would block, and a huge file would fill the memory.
    std::uintmax_t file_size = 0;
#ifdef PPO_HAVE_POSIX
    struct stat info {};
    if (::stat(path.c_str(), &info) != 0) return fail(LoadStatus::Missing, "cannot open the checkpoint: no such file");
    if (S_ISDIR(info.st_mode)) return fail(LoadStatus::Missing, "is a directory, not a checkpoint file");
    if (!S_ISREG(info.st_mode)) return fail(LoadStatus::NotACheckpoint, "is not a regular file (a device or a pipe), not a checkpoint");
    file_size = std::uintmax_t(info.st_size);
#endif
    // Never more than this build's own checkpoint is read: a larger file is refused from its first
    // bytes (other sizes, or bytes too many), without holding all of it.
    const std::size_t own_size = checkpoint_bytes(mine.size(), own_params, own_obs_dim);
    std::FILE* file = std::fopen(path.c_str(), "rb");
    if (!file) return fail(LoadStatus::Missing, std::string("cannot open the checkpoint (missing or unreadable): ") + std::strerror(errno));
#ifndef PPO_HAVE_POSIX
    if (std::fseek(file, 0, SEEK_END) == 0 && std::ftell(file) >= 0) file_size = std::uintmax_t(std::ftell(file));
    std::rewind(file);
#endif
    // One byte more than we would accept, to see a file that is too long (or grew since its size).
    std::vector<unsigned char> bytes(std::size_t(std::min<std::uintmax_t>(file_size, own_size)) + 1);
    const std::size_t got = std::fread(bytes.data(), 1, bytes.size(), file);
    const bool read_error = std::ferror(file) != 0;
    const int read_errno = errno;
    std::fclose(file);
    if (read_error) return fail(LoadStatus::Missing, std::string("cannot read the checkpoint: ") + std::strerror(read_errno));
    bytes.resize(got);

    std::size_t at = 0;
    auto read = [&](void* out, std::size_t n) {
        if (at + n > bytes.size()) return false;
        if (n > 0) std::memcpy(out, bytes.data() + at, n);
        at += n;
        return true;
    };
    char magic[8];
    std::uint32_t version = 0, count = 0;
    if (!read(magic, 8)) return fail(LoadStatus::Truncated, "truncated: shorter than the header");
    if (std::memcmp(magic, checkpoint_magic, 8) != 0) return fail(LoadStatus::NotACheckpoint, "not a PPO checkpoint (wrong magic number)");
    if (!read(&version, 4) || !read(&count, 4)) return fail(LoadStatus::Truncated, "truncated: shorter than the header");
    if (version != checkpoint_version)
        return fail(LoadStatus::WrongVersion, "format version " + std::to_string(version) + ", this program reads version " +
                                                  std::to_string(checkpoint_version));
    if (count > 64) return fail(LoadStatus::Corrupted, "corrupted: the shape record is implausible");
    std::vector<std::uint32_t> shape(count);
    if (!read(shape.data(), 4 * std::size_t(count))) return fail(LoadStatus::Truncated, "truncated: the shape record is cut off");
    const bool longer_than_mine = got > own_size;  // only the first own_size + 1 bytes were read
    if (longer_than_mine && shape != mine)
        return fail(LoadStatus::OtherSizes, "made for other sizes: file has [" + shape_text(shape) + "], this program has [" + shape_text(mine) + "]");
    if (longer_than_mine)
        return fail(LoadStatus::Corrupted, "corrupted: bytes too many (the file has " + std::to_string(file_size) + ", a checkpoint of these sizes " +
                                               std::to_string(own_size) + ")");
    const std::size_t num_params = count > 3 ? shape[3] : 0;
    const std::size_t obs_dim = count > 1 ? shape[1] : 0;
    const std::size_t expected = checkpoint_bytes(count, num_params, obs_dim);
    if (bytes.size() < expected) return fail(LoadStatus::Truncated, "truncated: " + std::to_string(bytes.size()) + " bytes of " + std::to_string(expected));
    if (bytes.size() > expected) return fail(LoadStatus::Corrupted, "corrupted: " + std::to_string(bytes.size() - expected) + " bytes too many");
    std::uint64_t stored = 0;
    std::memcpy(&stored, bytes.data() + expected - 8, 8);
    if (stored != fnv1a(bytes.data(), expected - 8)) return fail(LoadStatus::Corrupted, "corrupted: the checksum does not match");
    if (shape != mine)
        return fail(LoadStatus::OtherSizes, "made for other sizes (kind, obs, action, params, actor layers/widths/activation, critic ...): file has [" +
                                                shape_text(shape) + "], this program has [" + shape_text(mine) + "]");
    // Read into copies, check that every number can be used, and only then take them.
    CheckpointContents stats{shape, std::vector<double>(own_params), std::vector<double>(own_obs_dim), std::vector<double>(own_obs_dim), 0.0};
    std::vector<double>& params = stats.params;
    read(params.data(), 8 * params.size());
    read(stats.obs_mean.data(), 8 * own_obs_dim);
    read(stats.obs_var.data(), 8 * own_obs_dim);
    read(&stats.obs_count, 8);
    for (std::size_t i = 0; i < params.size(); ++i)
        if (!std::isfinite(params[i])) return fail(LoadStatus::Corrupted, "corrupted: parameter " + std::to_string(i) + " is not finite");
    for (std::size_t i = 0; i < own_obs_dim; ++i) {
        if (!std::isfinite(stats.obs_mean[i])) return fail(LoadStatus::Corrupted, "corrupted: observation mean " + std::to_string(i) + " is not finite");
        if (!(stats.obs_var[i] >= 0.0) || !std::isfinite(stats.obs_var[i]))
            return fail(LoadStatus::Corrupted, "corrupted: observation variance " + std::to_string(i) + " is negative or not finite");
    }
    if (!(stats.obs_count > 0.0) || !std::isfinite(stats.obs_count)) return fail(LoadStatus::Corrupted, "corrupted: the observation count is not a positive number");
    out = std::move(stats);
    return {};
}

// Loads into `agent` only if every check passes; on failure the agent is untouched.
template <class S>
LoadResult load_agent(Agent<S>& agent, const std::string& path) {
    using Model = typename S::Model;
    CheckpointContents contents;
    const LoadResult result = load_checkpoint(path, checkpoint_shape<Model>(), Model::num_params, Model::obs_dim, contents);
    if (result.status != LoadStatus::Ok) return result;
    std::copy(contents.params.begin(), contents.params.end(), agent.model.params());
    std::copy(contents.obs_mean.begin(), contents.obs_mean.end(), agent.obs_stats.mean.begin());
    std::copy(contents.obs_var.begin(), contents.obs_var.end(), agent.obs_stats.var.begin());
    agent.obs_stats.count = contents.obs_count;
    return result;
}

// =================================================================================================
// Appendix B. A configuration that cannot work: compile errors that say why
// =================================================================================================
// Why it exists: a setting that cannot work (minibatches that do not divide the batch, a clip range
// of 0) should stop the build with a sentence, not train garbage or fail deep in a template.
// tests/bad_config.cpp tries each.

// The environment contract (appendix G): contract::Check<Env, Policy> asserts it one member at a
// time; has_svg_drawing<Env> says whether --replay can draw it.
namespace contract {
template <class Env, class Policy> struct Check;
template <class E, class = void> struct has_svg_drawing;
}  // namespace contract

// The model a configuration trains, put together from its policy and its two networks: there is
// no separate Model to name, so none can disagree with them.
template <class Config, class = void> struct names_a_model : std::false_type {};
template <class Config> struct names_a_model<Config, std::void_t<typename Config::Model>> : std::true_type {};
template <class Config, class = void> struct has_initial_log_std : std::false_type {};
template <class Config> struct has_initial_log_std<Config, std::void_t<decltype(Config::initial_log_std)>> : std::true_type {};
template <class Config, class = void> struct has_scale_actions : std::false_type {};
template <class Config> struct has_scale_actions<Config, std::void_t<decltype(Config::scale_actions)>> : std::true_type {};
template <class Config>
struct has_gaussian_constants : std::bool_constant<has_initial_log_std<Config>::value && has_scale_actions<Config>::value> {};
template <class Config>
struct has_a_gaussian_constant : std::bool_constant<has_initial_log_std<Config>::value || has_scale_actions<Config>::value> {};
template <class Config>
struct ModelCheck {
    static_assert(!names_a_model<Config>::value,
                  "a configuration names Policy, Actor and Critic, not a Model: the trainer puts the model together from them");
    static_assert(has_model_parts<Config>::value,
                  "a configuration needs `using Policy` (ppo::Categorical<K> or ppo::Gaussian<D>), `using Actor` and `using Critic` (ppo::Mlp)");
};
template <class Config, bool>
struct ModelParts : ModelCheck<Config> {
    using type = ActorCritic<typename Config::Policy, typename Config::Actor, typename Config::Critic>;
};
template <class Config>
struct ModelParts<Config, false> : ModelCheck<Config> {  // a stand-in, so that the message above is the only error
    using type = ActorCritic<Categorical<2>, Mlp<1, 2, Activation::Relu, 1>, Mlp<1, 1, Activation::Relu, 1>>;
};

// The minibatches must divide the batch: a check of its own, so that the error names both numbers
// ("In instantiation of MinibatchesDivideTheBatch<512, 3>": 512 samples, 3 minibatches).
template <int BatchSize, int NumMinibatches>
struct MinibatchesDivideTheBatch {
    static_assert(BatchSize % NumMinibatches == 0, "the minibatches must divide the batch (num_envs * num_steps)");
    static constexpr bool value = true;
};

// Every check of a configuration, at compile time.
template <class Config>
struct ConfigChecks {
    using Model = ModelOf<Config>;
    using Env = typename Config::Env;
    using Policy = typename Model::Policy;
    static constexpr int batch_size = Config::num_envs * Config::num_steps;
    static constexpr int minibatch_size = Config::num_minibatches >= 1 ? batch_size / Config::num_minibatches : 0;

    static_assert(contract::Check<Env, Policy>::obs_dim == Model::obs_dim, "the networks' input size must be the environment's observation size");
    static_assert(Config::num_envs >= 1 && Config::num_steps >= 1, "a rollout needs at least one environment and one step");
    static_assert(batch_size <= (1 << 20), "a rollout (num_envs * num_steps) of more than 2^20 samples does not fit in memory here");
    static_assert(Config::num_minibatches >= 1, "num_minibatches must be at least 1");
    static_assert(Config::total_steps >= 1 && Config::total_steps <= (1LL << 40), "total_steps must lie in [1, 2^40]");
    static_assert(Config::eval_every_updates >= 1, "eval_every_updates must be at least 1 (an evaluation every that many updates)");
    static_assert(Config::periodic_eval_episodes >= 1, "periodic_eval_episodes must be at least 1");
    static_assert(Config::log_every_episodes >= 1, "log_every_episodes must be at least 1");
    static_assert(Config::obs_clip > 0.0 && Config::reward_clip > 0.0, "obs_clip and reward_clip must be positive");
    static_assert(MinibatchesDivideTheBatch<batch_size, Config::num_minibatches >= 1 ? Config::num_minibatches : 1>::value,
                  "the minibatches must divide the batch (num_envs * num_steps)");
    static_assert(minibatch_size >= 2, "a minibatch needs two samples to normalize advantages (std uses n - 1)");
    static_assert(Config::clip_range > 0.0 && Config::clip_range < 1.0, "the clip range must lie in (0, 1)");
    static_assert(Config::gamma > 0.0 && Config::gamma <= 1.0, "gamma must lie in (0, 1]");
    static_assert(Config::gae_lambda >= 0.0 && Config::gae_lambda <= 1.0, "GAE lambda must lie in [0, 1]");
    static_assert(Config::update_epochs >= 1, "at least one epoch per update");
    static_assert(Config::learning_rate_actor > 0.0 && Config::learning_rate_critic > 0.0, "learning rates must be positive");
    static_assert(Config::adam_eps_sqrt >= 0.0, "adam_eps_sqrt must be at least 0 (0: no floor)");
    static_assert(Config::obs_stats_warmup_rollouts >= 0, "obs_stats_warmup_rollouts must be at least 0 (0: no warm-up)");
    static_assert(Config::obs_stats_warmup_rollouts == 0 || Config::normalize_observations,
                  "a warm-up of the observation statistics needs normalize_observations");
    static_assert(Policy::discrete || has_gaussian_constants<Config>::value,
                  "a Gaussian policy needs initial_log_std and scale_actions: derive its configuration from ppo::ContinuousDefaults");
    static_assert(!Policy::discrete || !has_a_gaussian_constant<Config>::value,
                  "a categorical policy has no initial_log_std or scale_actions (a Gaussian policy's: ppo::ContinuousDefaults)");
};

// A configuration's constants as values, unchecked (--config also reads ppo::Defaults' with it).
template <class Config>
constexpr Hyperparameters constants_of() {
    Hyperparameters h{};
    h.total_steps = Config::total_steps;
    h.gamma = Config::gamma;
    h.gae_lambda = Config::gae_lambda;
    h.bootstrap_truncated = Config::bootstrap_truncated;
    h.update_epochs = Config::update_epochs;
    h.num_minibatches = Config::num_minibatches;
    h.clip_range = Config::clip_range;
    h.entropy_coef = Config::entropy_coef;
    h.value_coef = Config::value_coef;
    h.clip_value_loss = Config::clip_value_loss;
    h.normalize_advantages = Config::normalize_advantages;
    h.advantage_std_unbiased = Config::advantage_std_unbiased;
    h.max_grad_norm = Config::max_grad_norm;
    h.target_kl = Config::target_kl;
    h.learning_rate_actor = Config::learning_rate_actor;
    h.learning_rate_critic = Config::learning_rate_critic;
    h.anneal_lr = Config::anneal_lr;
    h.adam_eps = Config::adam_eps;
    h.adam_eps_sqrt = Config::adam_eps_sqrt;
    h.orthogonal_init = Config::orthogonal_init;
    h.actor_last_layer_scale = Config::actor_last_layer_scale;
    h.critic_last_layer_scale = Config::critic_last_layer_scale;
    h.normalize_observations = Config::normalize_observations;
    h.obs_stats_warmup_rollouts = Config::obs_stats_warmup_rollouts;
    h.obs_clip = Config::obs_clip;
    h.normalize_rewards = Config::normalize_rewards;
    h.reward_clip = Config::reward_clip;
    h.early_stop = Config::early_stop;
    h.eval_every_updates = Config::eval_every_updates;
    h.periodic_eval_episodes = Config::periodic_eval_episodes;
    h.log_every_episodes = Config::log_every_episodes;
    if constexpr (has_gaussian_constants<Config>::value) {
        h.initial_log_std = Config::initial_log_std;
        h.scale_actions = Config::scale_actions;
    }
    return h;
}

// A configuration's constants as values, once its checks have passed (instantiating ConfigChecks
// fires them): what a run is made with.
template <class Config>
constexpr Hyperparameters hyperparameters() {
    static_assert(sizeof(ConfigChecks<Config>) > 0, "the checks above");
    return constants_of<Config>();
}

// The same rules for values chosen at run time (the tools' --set, or an engineer's own
// Hyperparameters): what is wrong with `h` for a batch of `batch_size` samples, in the words of the
// static_asserts above (CMakeLists.txt's SetRefused tests compare the two), or null if none is.
inline const char* hyperparameter_problem(const Hyperparameters& h, int batch_size) {
    if (h.num_minibatches < 1) return "num_minibatches must be at least 1";
    if (h.total_steps < 1 || h.total_steps > (1LL << 40)) return "total_steps must lie in [1, 2^40]";
    if (h.eval_every_updates < 1) return "eval_every_updates must be at least 1 (an evaluation every that many updates)";
    if (h.periodic_eval_episodes < 1) return "periodic_eval_episodes must be at least 1";
    if (h.log_every_episodes < 1) return "log_every_episodes must be at least 1";
    if (!(h.obs_clip > 0.0 && h.reward_clip > 0.0)) return "obs_clip and reward_clip must be positive";
    if (batch_size % h.num_minibatches != 0) return "the minibatches must divide the batch (num_envs * num_steps)";
    if (batch_size / h.num_minibatches < 2) return "a minibatch needs two samples to normalize advantages (std uses n - 1)";
    if (!(h.clip_range > 0.0 && h.clip_range < 1.0)) return "the clip range must lie in (0, 1)";
    if (!(h.gamma > 0.0 && h.gamma <= 1.0)) return "gamma must lie in (0, 1]";
    if (!(h.gae_lambda >= 0.0 && h.gae_lambda <= 1.0)) return "GAE lambda must lie in [0, 1]";
    if (h.update_epochs < 1) return "at least one epoch per update";
    if (!(h.learning_rate_actor > 0.0 && h.learning_rate_critic > 0.0)) return "learning rates must be positive";
    if (!(h.adam_eps_sqrt >= 0.0)) return "adam_eps_sqrt must be at least 0 (0: no floor)";
    if (h.obs_stats_warmup_rollouts < 0) return "obs_stats_warmup_rollouts must be at least 0 (0: no warm-up)";
    if (h.obs_stats_warmup_rollouts != 0 && !h.normalize_observations)
        return "a warm-up of the observation statistics needs normalize_observations";
    return nullptr;
}

// =================================================================================================
// Appendix C. Training's extras: RLtools' warm-up, the safety, the records
// =================================================================================================
// Why it exists: RLtools freezes its observation statistics after a warm-up, which its preset
// follows; a loss that blows up (NaN, infinity) must not cost the agent trained so far; and
// CleanRL logs to TensorBoard, where a trainer here keeps its records itself (TrainResult, which
// --csv, --stats and --dashboard write) and prints the seed's progress line. None of it changes
// what is learned.

// RLtools' observation warm-up (obs_stats_warmup_rollouts > 0): the first policy plays that many
// rollouts on the raw observations, which give the statistics, frozen from then on; nothing is
// learned from them and they are not counted in env_steps. With 0, the statistics follow every
// observation of training (Gymnasium's NormalizeObservation).
template <class S>
void Trainer<S>::warm_up_observation_statistics() {
    if (h.obs_stats_warmup_rollouts > 0) {
        for (int r = 0; r < h.obs_stats_warmup_rollouts; ++r) {
            for (int t = 0; t < T; ++t) {
                for (int e = 0; e < N; ++e) {
                    agent.obs_stats.update(obs[e].data());
                    std::array<double, action_size> action{};
                    select_action(agent.model, obs[e].data(), rng, action.data());
                    const StepResult<obs_dim> step = envs[e].step(agent.env_action(action.data()).data());
                    obs[e] = (step.terminated || step.truncated) ? envs[e].reset() : step.observation;
                }
            }
        }
        agent.stats_frozen = true;
        for (int e = 0; e < N; ++e) obs[e] = agent.prepare(envs[e].reset(), false);
    }
}

// Adam's step, with the safety that keeps a blow-up from costing the agent: a step is taken only
// from a finite loss and gradient, the parameters before it are kept (last_good_params), and the
// parameters after it are checked, so that a blow-up on an update's last step is caught too.
// On a failure the outcome says what was not finite, and training stops with the kept agent.
template <class S>
bool Trainer<S>::guarded_step(UpdateOutcome& outcome, double grad_norm) {
    const char* not_finite = !std::isfinite(outcome.last.loss) ? "loss" : !std::isfinite(grad_norm) ? "gradient" : nullptr;
    if (!not_finite) {
        std::copy(agent.model.params(), agent.model.params() + Model::num_params, last_good_params.begin());
        adam.step(agent.model.params(), agent.model.grads(), Model::critic_offset,
                  outcome.learning_rate_actor, outcome.learning_rate_critic);
        if (!all_finite(agent.model.params(), Model::num_params)) not_finite = "parameters";
    }
    if (not_finite) {
        outcome.diverged = true;
        outcome.what = not_finite;
    }
    return !not_finite;
}

// Training runs sample_loss_fast; a learner reads, and may change, sample_loss_naive (section 9).
// They must agree to the last bit, so training's first minibatch is computed both ways: a change
// made to one and not to the other stops training with a sentence, instead of silently training
// the unchanged one. (Nothing carries over from either computation: the numbers stay the same.)
template <class S>
void Trainer<S>::check_the_two_losses_agree(const Minibatch& batch, const LossSettings& settings) {
    LossSettings on_tape = settings;
    on_tape.batched_layers = false;
    const LossStats reference = loss_and_gradients(agent.model, batch, on_tape);
    std::copy(agent.model.grads(), agent.model.grads() + Model::num_params, reference_grads.begin());
    const LossStats fast = loss_and_gradients(agent.model, batch, settings);
    if (!std::isfinite(fast.loss)) return;  // a blow-up: the safety below handles it, whichever way computed
    if (std::memcmp(&reference, &fast, sizeof fast) == 0 &&
        std::memcmp(reference_grads.data(), agent.model.grads(), sizeof reference_grads) == 0)
        return;
    std::fprintf(stderr, "ppo: sample_loss_fast and sample_loss_naive (ppo.hpp section 9) give different losses or gradients "
                         "(loss %.17g against %.17g): a change to one must be made to the other too\n", fast.loss, reference.loss);
    std::exit(1);
}

// A loss, a gradient or the parameters came out NaN or infinite: back to the last good agent.
template <class S>
void Trainer<S>::keep_last_good_agent(TrainResult& result, const char* what) {
    std::copy(last_good_params.begin(), last_good_params.end(), agent.model.params());
    std::fprintf(stderr, "update %lld: the %s is not finite; training stops and keeps the last agent whose loss was finite\n",
                 result.updates, what);
    result.diverged = true;
}

// The last optimizer step's result has not been through a loss yet: check it on one minibatch.
template <class S>
void Trainer<S>::check_final_agent(TrainResult& result) {
    if (result.diverged || result.updates == 0) return;
    if (std::isfinite(loss_and_gradients(agent.model, minibatch(0), h).loss)) return;
    std::copy(last_good_params.begin(), last_good_params.end(), agent.model.params());
    std::fprintf(stderr, "after update %lld: the loss is not finite; training stops and keeps the last agent whose loss was finite\n",
                 result.updates);
    result.diverged = true;
}

// One point per finished episode, reserved up front for a million episodes (24 MB at most, and
// only what is used is touched), so training does not reallocate; a longer run grows it now
// and then. The same for the updates and the evaluations.
template <class S>
void Trainer<S>::reserve_logs(TrainResult& result, long long num_updates) const {
    const long long most = 1 << 20;
    result.curve.reserve(std::size_t(std::min<long long>(num_updates * A::batch_size + N, most)));
    result.update_log.reserve(std::size_t(std::min<long long>(num_updates, most)));
    result.evaluations.reserve(std::size_t(std::min<long long>(num_updates / h.eval_every_updates + 1, most)));
}

// Environment e's episode ended at `env_steps`: its point on the curve, and the window of the
// last 100 returns that the progress line shows.
template <class S>
void Trainer<S>::record_episode(TrainResult& result, int e, long long env_steps) {
    ++result.episodes;
    CurvePoint point;
    point.env_steps = env_steps;
    point.episode = result.episodes;
    point.episode_return = episode_return[e];
    result.curve.push_back(point);
    const std::size_t r = std::size_t(result.episodes - 1) % recent.size();
    recent_sum += episode_return[e] - recent[r];
    recent[r] = episode_return[e];
    episode_return[e] = 0.0;
}

// A running mean, so that the mean of n minibatches needs no storage: m += (x - m) / n.
template <class S>
void Trainer<S>::add_to_mean(UpdateOutcome& o, double grad_norm, int n) {
    auto add = [n](double& mean, double x) { mean += (x - mean) / n; };
    add(o.mean.pg_loss, o.last.pg_loss);
    add(o.mean.v_loss, o.last.v_loss);
    add(o.mean.entropy, o.last.entropy);
    add(o.mean.loss, o.last.loss);
    add(o.mean.approx_kl, o.last.approx_kl);
    add(o.mean.old_approx_kl, o.last.old_approx_kl);
    add(o.mean.clipfrac, o.last.clipfrac);
    add(o.grad_norm, grad_norm);
}

template <class S>
void Trainer<S>::record_update(TrainResult& result, long long update, const UpdateOutcome& outcome, Clock::time_point update_start) {
    result.update_seconds += seconds_since(update_start);
    result.update_samples += outcome.samples;
    result.updates = update;
    double mean_value = 0, mean_return = 0;
    for (int i = 0; i < A::batch_size; ++i) {
        mean_value += memory.values[i];
        mean_return += memory.returns[i];
    }
    double policy_std = 0;
    for (int j = 0; j < Policy::num_own_params; ++j)
        policy_std += portable::exp(agent.model.params()[Model::own_offset + j]) / Policy::num_own_params;
    UpdateRecord record;
    record.update = update;
    record.env_steps = result.env_steps;
    record.learning_rate_actor = outcome.learning_rate_actor;
    record.learning_rate_critic = outcome.learning_rate_critic;
    record.stats = outcome.mean;
    record.explained_variance = explained_variance();
    record.grad_norm = outcome.grad_norm;
    record.policy_std = policy_std;
    record.mean_value = mean_value / A::batch_size;
    record.mean_return = mean_return / A::batch_size;
    result.update_log.push_back(record);
}

// How much of the returns' variance the critic explains: 1 is perfect, 0 no better than a
// constant, negative worse (CleanRL logs it).
template <class S>
double Trainer<S>::explained_variance() const {
    double mean_r = 0, mean_d = 0;
    for (int i = 0; i < A::batch_size; ++i) {
        mean_r += memory.returns[i];
        mean_d += memory.returns[i] - memory.values[i];
    }
    mean_r /= A::batch_size;
    mean_d /= A::batch_size;
    double var_r = 0, var_d = 0;
    for (int i = 0; i < A::batch_size; ++i) {
        const double r = memory.returns[i] - mean_r;
        const double d = memory.returns[i] - memory.values[i] - mean_d;
        var_r += r * r;
        var_d += d * d;
    }
    return var_r == 0 ? 0.0 : 1.0 - var_d / var_r;
}

// Progress, as the seed prints it: every log_every_episodes episodes.
template <class S>
void Trainer<S>::log_progress(const TrainResult& result) {
    if (result.episodes < episodes_logged + h.log_every_episodes) return;
    episodes_logged = result.episodes;
    const int window = std::min<int>(result.episodes, int(recent.size()));
    // Steps per second of training alone: rollouts and updates, not the periodic evaluations.
    std::printf("episode %6d  return %7.1f  mean of last %d %7.1f  env steps %8lld  steps/s %.0f\n",
                result.episodes, result.curve.back().episode_return, window, recent_sum / window,
                result.env_steps, result.env_steps / std::max(1e-9, result.rollout_seconds + result.update_seconds));
    const UpdateRecord& u = result.update_log.back();  // means over the update's minibatches
    std::printf("    update %lld: pg_loss %+.4f  v_loss %.4f  entropy %.3f  approx_kl %.4f  clipfrac %.3f  explained_var %.3f\n",
                result.updates, u.stats.pg_loss, u.stats.v_loss, u.stats.entropy, u.stats.approx_kl, u.stats.clipfrac,
                u.explained_variance);
}

// =================================================================================================
// Appendix D. Portable math: exp, log, tanh, sin and cos that round the same everywhere
// =================================================================================================
// Why they exist: which last bit std::exp and friends round to is each library's choice (section 1).

namespace portable {

[[gnu::always_inline]] inline double from_bits(std::uint64_t bits) { double d; std::memcpy(&d, &bits, sizeof d); return d; }
[[gnu::always_inline]] inline std::uint64_t to_bits(double d) { std::uint64_t bits; std::memcpy(&bits, &d, sizeof bits); return bits; }
// 2^k for k in [-1022, 1023], written straight into the exponent bits.
inline double two_to(std::int64_t k) { return from_bits(std::uint64_t(k + 1023) << 52); }
// 2^k for a whole number k in [-1022, 1023] held in a double, with no conversion to an integer type
// (x86 vectors before AVX-512 have none, and a loop with one does not vectorize: tanh's, below):
// 2^52 + 1023 + k is exact and holds 1023 + k in its low bits, which a shift by 52 moves into the
// exponent (the 2^52 part falls off the top).
[[gnu::always_inline]] inline double two_to_whole(double k) { return from_bits(to_bits(k + (0x1p52 + 1023.0)) << 52); }
// Adding and subtracting 1.5 * 2^52 rounds any |x| < 2^51 to the nearest integer.
inline double round_to_integer(double x) { return (x + 0x1.8p52) - 0x1.8p52; }

constexpr double ln2_hi = 0x1.62e42fee00000p-1;  // ln 2 = ln2_hi + ln2_lo; ln2_hi has 32 bits,
constexpr double ln2_lo = 0x1.a39ef35793c76p-33; // so k * ln2_hi is exact for |k| < 2^21
constexpr double inverse_ln2 = 1.4426950408889634;  // 1 / ln 2, rounded

// The polynomials below are evaluated by Estrin's scheme rather than Horner's: Horner's
// ((c3 x + c2) x + c1) x + c0 is one chain of dependent multiplies and adds, each waiting on the
// one before; Estrin pairs the terms, (c0 + c1 x) + (c2 + c3 x) x^2, so the pairs are computed side
// by side and the chain is only log2(terms) long (`make bench` times the activations).
// A polynomial of degree 1 to 31 in x, coefficients c[0] + c[1] x + ...: pairs, then pairs of pairs.
template <std::size_t N>
[[gnu::always_inline]] inline double estrin(const std::array<double, N>& c, double x) {
    static_assert(N >= 2 && N <= 32, "estrin: 2 to 32 coefficients");
    std::array<double, (N + 1) / 2> level{};
#pragma GCC unroll 16
    for (std::size_t k = 0; k < N / 2; ++k) level[k] = c[2 * k] + c[2 * k + 1] * x;
    if (N % 2) level[N / 2] = c[N - 1];
    double power = x * x;  // the step between neighbours at this level: x^2, x^4, x^8, x^16
    // The number of terms at each level, known at compile time: the loops below have fixed trip
    // counts, so the compiler unrolls them completely and a loop of calls (tanh over a layer)
    // vectorizes. The sums are the same, in the same order.
    constexpr std::array<std::size_t, 4> counts{(N + 1) / 2, ((N + 1) / 2 + 1) / 2, (((N + 1) / 2 + 1) / 2 + 1) / 2,
                                                ((((N + 1) / 2 + 1) / 2 + 1) / 2 + 1) / 2};
    constexpr std::size_t levels = (counts[0] > 1) + (counts[1] > 1) + (counts[2] > 1) + (counts[3] > 1);
#pragma GCC unroll 4
    for (std::size_t l = 0; l < levels; ++l) {
        const std::size_t count = counts[l];
#pragma GCC unroll 16
        for (std::size_t k = 0; k < count / 2; ++k) level[k] = level[2 * k] + level[2 * k + 1] * power;
        if (count % 2) level[count / 2] = level[count - 1];
        power *= power;
    }
    return level[0];
}

// e^r - 1 - r for |r| <= ln2/2: the Taylor series r^2/2! + ... + r^13/13! (the first term left
// out is under 5e-18 relative). Kept apart from r so that callers add the small part last.
// (The coefficients are named, not local, so that --export can write them into its C header.)
inline constexpr std::array<double, 12> inverse_factorial = [] {  // 1/2!, 1/3!, ..., 1/13!
    std::array<double, 12> c{};
    double f = 2.0;
    for (int n = 0; n < 12; ++n) { c[n] = 1.0 / f; f *= n + 3; }
    return c;
}();
[[gnu::always_inline]] inline double expm1_tail(double r) {
    return (r * r) * estrin(inverse_factorial, r);
}

// e^x. Write x = k ln2 + r with k an integer and |r| <= ln2/2; then e^x = 2^k e^r.
inline double exp(double x) {
    if (x != x) return x;                        // NaN
    if (x > 709.782712893384) return HUGE_VAL;   // beyond the largest double
    if (x < -745.1332191019412) return 0.0;      // below the smallest
    const double k = round_to_integer(x * inverse_ln2);
    const double r = (x - k * ln2_hi) - k * ln2_lo;              // in two steps: k ln2 loses no bits
    const double e_r = 1.0 + (r + expm1_tail(r));
    const std::int64_t half = std::int64_t(k) / 2;  // 2^k in two factors, so each is a normal double
    return (e_r * two_to(half)) * two_to(std::int64_t(k) - half);
}

// e^t - 1 for |t| <= 40, branch-free so that a loop of them vectorizes (tanh, below).
// e^t - 1 = (2^k - 1) + 2^k r + 2^k (e^r - 1 - r), added in that order: the first two are nearly
// exact, and the small third part is added last.
[[gnu::always_inline]] inline double expm1_bounded(double t) {
    const double k = round_to_integer(t * inverse_ln2);
    const double r = (t - k * ln2_hi) - k * ln2_lo;
    const double two_k = two_to_whole(k);
    return ((two_k - 1.0) + two_k * r) + two_k * expm1_tail(r);
}

// tanh(x), odd, so computed for a = |x| and given x's sign. Below a = 0.55 its Taylor series
// a + a^3 (c[0] + c[1] a^2 + ...) = a - a^3/3 + 2a^5/15 - ... (20 terms; the coefficients come from
// tanh' = 1 - tanh^2), by Estrin's scheme in z = a^2, whose chain is 5 steps long where Horner's
// would be 19. Above, from m = e^{2a} - 1: tanh a = m / (m + 2). Past a = 20, tanh is 1 to the last bit.
// Both branches are plain arithmetic, so a layer's loop of tanh vectorizes (computing both and
// choosing). For that g++ must see the whole of it inside the loop: always_inline here and on every
// function under it (expm1_bounded, expm1_tail, estrin: left to itself, g++ kept estrin a call in
// some programs and tanh ran several times slower), and every inner loop with a fixed trip count,
// unrolled (the pragmas).
inline constexpr std::array<double, 19> tanh_series = [] {  // tanh a = a + a^3 sum c[n] a^(2n)
    std::array<double, 20> t{};  // t[n]: the coefficient of a^(2n+1), t[0] = 1
    t[0] = 1.0;
    for (int n = 1; n < 20; ++n) {
        double s = 0.0;
        for (int k = 0; k < n; ++k) s += t[k] * t[n - 1 - k];
        t[n] = -s / (2 * n + 1);
    }
    std::array<double, 19> c{};
    for (int n = 0; n < 19; ++n) c[n] = t[n + 1];
    return c;
}();
[[gnu::always_inline]] inline double tanh(double x) {
    double a = std::fabs(x);
    a = a > 20.0 ? 20.0 : a;  // a NaN stays NaN
    const double z = a * a;
    const double small = a + a * z * estrin(tanh_series, z);
    const double m = expm1_bounded(2.0 * a);
    const double large = m / (m + 2.0);
    return std::copysign(a < 0.55 ? small : large, x);
}

// log(x). Write x = 2^e m with m in [sqrt(1/2), sqrt(2)) and f = m - 1. With s = f / (2 + f),
// log(1 + f) = 2 atanh(s) = 2s + (2/3) s^3 + (2/5) s^5 + ..., and |s| < 0.172, so ten terms
// suffice. It is summed as f - (f^2/2 - s (f^2/2 + R)), R = (2/3) s^2 + (2/5) s^4 + ..., which
// keeps the big part f exact and rounds only the small ones.
inline double log(double x) {
    if (x != x || x < 0.0) return std::numeric_limits<double>::quiet_NaN();
    if (x == 0.0) return -HUGE_VAL;
    if (x == HUGE_VAL) return x;
    int e = 0;
    if (x < 0x1p-1022) { x *= 0x1p54; e = -54; }  // a subnormal: make it normal first
    const std::uint64_t bits = to_bits(x);
    e += int(bits >> 52) - 1023;
    double m = from_bits((bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL);  // in [1, 2)
    if (m > 1.4142135623730951) { m *= 0.5; e += 1; }
    constexpr std::array<double, 9> c{2.0 / 3, 2.0 / 5, 2.0 / 7, 2.0 / 9, 2.0 / 11, 2.0 / 13, 2.0 / 15, 2.0 / 17, 2.0 / 19};
    const double f = m - 1.0, s = f / (2.0 + f), s2 = s * s;
    const double R = s2 * estrin(c, s2);
    const double half_f2 = 0.5 * f * f, k = double(e);
    return k * ln2_hi - ((half_f2 - (s * (half_f2 + R) + k * ln2_lo)) - f);
}

// sin and cos. Write x = k pi/2 + y with |y| <= pi/4; then sin x is one of +-sin y, +-cos y,
// chosen by k mod 4. y must be exact to the last bit even when x is close to a multiple of pi/2,
// so pi/2 is used in three pieces (33 + 33 + 53 bits) and y is kept as hi + lo. Exact for
// |x| < 2^20 (about a million radians), which any angle here is; beyond, still the same on every
// machine, only less accurate.
struct ReducedAngle {
    double hi, lo;  // y = hi + lo, |y| <= pi/4
    int quadrant;   // k mod 4
};
inline ReducedAngle reduce_angle(double x) {
    constexpr double two_over_pi = 0x1.45f306dc9c883p-1;
    constexpr double pio2_1 = 0x1.921fb544p+0;             // the first 33 bits of pi/2
    constexpr double pio2_2 = 0x1.0b4611a6p-34;            // the next 33
    constexpr double pio2_3 = 0x1.3198a2e037073p-69;       // the next 53
    const double k = round_to_integer(x * two_over_pi);
    const double r1 = x - k * pio2_1;                      // exact: k * pio2_1 has <= 53 bits
    const double w = k * pio2_2;                           // exact likewise
    const double r2 = r1 - w;
    const double w_lo = k * pio2_3 - ((r1 - r2) - w);      // what r2 lost, and the last piece
    const double hi = r2 - w_lo;
    return {hi, (r2 - hi) - w_lo, int(std::int64_t(k) & 3)};
}
// sin(y + lo) for |y| <= pi/4: y - y^3/3! + ... - y^15/15! + y^17/17!, plus lo * cos y.
inline double sin_reduced(double y, double lo) {
    constexpr std::array<double, 8> c{-1.0 / 6, 1.0 / 120, -1.0 / 5040, 1.0 / 362880, -1.0 / 39916800,
                                      1.0 / 6227020800, -1.0 / 1307674368000, 1.0 / 355687428096000};
    const double z = y * y;
    return y + (z * y * estrin(c, z) + lo * (1.0 - 0.5 * z));
}
// cos(y + lo) for |y| <= pi/4: 1 - y^2/2! + ... + y^16/16!, minus lo * sin y. 1 - y^2/2 is
// rounded once and its rounding error added back, so the result keeps every bit.
inline double cos_reduced(double y, double lo) {
    constexpr std::array<double, 7> c{1.0 / 24, -1.0 / 720, 1.0 / 40320, -1.0 / 3628800, 1.0 / 479001600,
                                      -1.0 / 87178291200, 1.0 / 20922789888000};
    const double z = y * y;
    const double half_z = 0.5 * z, w = 1.0 - half_z;
    return w + (((1.0 - w) - half_z) + (z * z * estrin(c, z) - y * lo));
}
inline double sin(double x) {
    const ReducedAngle r = reduce_angle(x);
    switch (r.quadrant) {
        case 0: return sin_reduced(r.hi, r.lo);
        case 1: return cos_reduced(r.hi, r.lo);
        case 2: return -sin_reduced(r.hi, r.lo);
        default: return -cos_reduced(r.hi, r.lo);
    }
}
inline double cos(double x) {
    const ReducedAngle r = reduce_angle(x);
    switch (r.quadrant) {
        case 0: return cos_reduced(r.hi, r.lo);
        case 1: return -sin_reduced(r.hi, r.lo);
        case 2: return -cos_reduced(r.hi, r.lo);
        default: return sin_reduced(r.hi, r.lo);
    }
}

}  // namespace portable

// =================================================================================================
// Appendix E. The fast layer kernels
// =================================================================================================
// Why they exist: the layers do nearly all of PPO's arithmetic. These do the plain loops' sums
// (section 2.3) in the same order, to the same bits, but many at a time in the vector lanes.

// How many doubles one vector register holds on the CPU compiled for. It sets how many sums the
// kernels below work on at once (enough to keep the CPU's adders busy), never the order in which
// any one sum is added, so it changes the speed and not one bit of a result.
#if defined(__AVX512F__)
constexpr int vector_lanes = 8;
#elif defined(__AVX__)
constexpr int vector_lanes = 4;
#else
constexpr int vector_lanes = 2;
#endif
// WebAssembly is compiled a second time, by the browser, whose register allocator keeps fewer
// running sums in registers than g++ does: a wide layer's forward is done there in a form that
// needs half as many at once (layer_forward_by_parity, below).
#if defined(__wasm__)
constexpr bool compiled_for_webassembly = true;
#else
constexpr bool compiled_for_webassembly = false;
#endif

// The fast layer forward. A wide layer (8 outputs or more) splits each output's sum in two, the
// even and the odd inputs, and works on a block of outputs at once: 2 x 4 vectors of sums stay in
// registers while the inputs stream past, eight independent chains of adds (one chain would wait
// on its own previous add at every step). A narrow layer (the logits, the value) has too few
// outputs to fill the lanes, so each output's sum is split into P = 8/Out partial sums over
// interleaved inputs. Either way the partial sums are added pairwise at the end, then the bias.
// (The sizes are template parameters even where a loop bound would do: clang then compiles the
// kernel for them, as g++ does anyway; given them at run time it kept a slower general loop. The
// loop over the block stays a loop: unrolled, g++ packs each output's even and odd sums into one
// vector where a vector holds two doubles, and loads W in halves; as a loop, it puts consecutive
// outputs in the lanes.)
template <int Block, int In, int Out>
void layer_forward_block(const double* w, const double* b, const double* x, double* z) {
    double even[Block] = {}, odd[Block] = {};
    int i = 0;
    for (; i + 1 < In; i += 2)
#pragma GCC unroll 1
        for (int k = 0; k < Block; ++k) {
            even[k] += w[i * Out + k] * x[i];
            odd[k] += w[(i + 1) * Out + k] * x[i + 1];
        }
    if (i < In)
        for (int k = 0; k < Block; ++k) even[k] += w[i * Out + k] * x[i];
    for (int k = 0; k < Block; ++k) z[k] = b[k] + (even[k] + odd[k]);
}
// A narrow layer for S samples at once (x and z: S consecutive rows): each sample's sums exactly
// as for one, and S times as many independent chains of adds while the weights are read once.
template <int In, int Out, int S>
void layer_forward_narrow(const double* w, const double* b, const double* x, double* z) {
    constexpr int P = 8 / Out, whole = In - In % P;
    double sum[S][P][Out] = {};
    for (int i = 0; i < whole; i += P)
        for (int s = 0; s < S; ++s)
            for (int p = 0; p < P; ++p)
                for (int o = 0; o < Out; ++o) sum[s][p][o] += w[(i + p) * Out + o] * x[s * In + i + p];
    for (int s = 0; s < S; ++s) {
        for (int i = whole; i < In; ++i)
            for (int o = 0; o < Out; ++o) sum[s][0][o] += w[i * Out + o] * x[s * In + i];
        for (int half = P / 2; half >= 1; half /= 2)  // pairwise: (s0 + s1) + (s2 + s3), ...
            for (int p = 0; p < half; ++p)
                for (int o = 0; o < Out; ++o) sum[s][p][o] = sum[s][2 * p][o] + sum[s][2 * p + 1][o];
        for (int o = 0; o < Out; ++o) z[s * Out + o] = b[o] + sum[s][0][o];
    }
}
// A wide layer of few inputs (In < 8: the observations) takes its outputs one at a time, each
// output's two sums as layer_forward_block makes them, in one loop that the compiler vectorizes
// over the outputs. (In blocks, clang for WebAssembly loaded all of a block's W before its first
// multiply, more vectors than the browser's compiler then kept in registers, and added up each
// block's sums one lane at a time.)
template <int In, int Out>
void layer_forward_few_inputs(const double* w, const double* b, const double* x_in, double* z) {
    double x[In];  // a copy: the compiler then knows the stores to z leave it alone
    for (int i = 0; i < In; ++i) x[i] = x_in[i];
    for (int k = 0; k < Out; ++k) {
        double even = 0.0, odd = 0.0;
        int i = 0;
        for (; i + 1 < In; i += 2) {
            even += w[i * Out + k] * x[i];
            odd += w[(i + 1) * Out + k] * x[i + 1];
        }
        if (i < In) even += w[i * Out + k] * x[i];
        z[k] = b[k] + (even + odd);
    }
}
// The form of a wide layer's forward for WebAssembly: a block's even sums first, then its odd
// ones. Each sum is the one layer_forward_block makes, added in the same order; the block is 8
// vectors wide, and only those 8 running sums are live at a time. (Given both sums of a block at
// once, the browser's compiler, V8's, kept one vector of sums on the stack, so that every add of
// it waited on a store and a load; g++ keeps them all in registers, and is faster in the form above.)
template <int Parity, int Block, int In, int Out>
void one_parity_sums(const double* w, const double* x, double* sum) {
    double s[Block] = {};
    for (int i = Parity; i < In; i += 2)
        for (int k = 0; k < Block; ++k) s[k] += w[i * Out + k] * x[i];
    for (int k = 0; k < Block; ++k) sum[k] = s[k];
}
template <int Block, int In, int Out>
void layer_forward_by_parity(const double* w, const double* b, const double* x, double* z) {
    double even[Block], odd[Block];
    one_parity_sums<0, Block, In, Out>(w, x, even);
    one_parity_sums<1, Block, In, Out>(w, x, odd);
    for (int k = 0; k < Block; ++k) z[k] = b[k] + (even[k] + odd[k]);
}
template <int In, int Out>
void layer_forward(const double* w, const double* b, const double* x, double* z) {
    if constexpr (Out >= 8 && In < 8) {
        layer_forward_few_inputs<In, Out>(w, b, x, z);
    } else if constexpr (Out >= 8 && compiled_for_webassembly) {
        constexpr int block = 8 * vector_lanes, whole = Out - Out % block;
        for (int o = 0; o < whole; o += block) layer_forward_by_parity<block, In, Out>(w + o, b + o, x, z + o);
        if constexpr (Out % block != 0) layer_forward_by_parity<Out % block, In, Out>(w + whole, b + whole, x, z + whole);
    } else if constexpr (Out >= 8) {
        constexpr int block = 4 * vector_lanes, whole = Out - Out % block;
        for (int o = 0; o < whole; o += block) layer_forward_block<block, In, Out>(w + o, b + o, x, z + o);
        if constexpr (Out % block != 0) layer_forward_block<Out % block, In, Out>(w + whole, b + whole, x, z + whole);
    } else {
        layer_forward_narrow<In, Out, 1>(w, b, x, z);
    }
}

// g++'s loop vectorizer compiles a wide layer's weight-gradient tile (below) with a shuffle after
// every load (each vector's lanes reversed), which its basic-block vectorizer alone does not (a
// narrow layer's tile it compiles better with both); other compilers have neither the problem nor
// the switch. (make bench shows the difference in the update's row.)
#if defined(__GNUC__) && !defined(__clang__)
#define PPO_BASIC_BLOCK_VECTORIZER_ONLY [[gnu::optimize("no-tree-loop-vectorize")]]
#else
#define PPO_BASIC_BLOCK_VECTORIZER_ONLY
#endif

// The weight gradient of a minibatch, fast: dW[i][o] += sum_s x[s][i] dz[s][o]. Two things make
// it fast. Tiles: a block of entries whose running sums stay in registers (eight vectors of them)
// while the samples stream past. A wide layer's tile is part of a row of W, the outputs in the
// vector lanes: per sample, one x[s][i] times consecutive dz[s][o]. A narrow layer (Out < 8) has
// too few outputs for that, so its tile is several inputs by all Out outputs. Chunks: the samples
// are taken 16 at a time (samples_per_chunk), all of W swept for each chunk, so that its rows of x
// and dz stay in the fastest cache instead of being read again from the slower one for every tile.
// Each entry's running sum is carried from chunk to chunk (stored in dW, loaded again), so it is
// added over the samples in order, exactly as the plain per-sample updates add it: the same bits.
template <int NI, int NO, int In, int Out>
[[gnu::always_inline]] inline void weight_gradient_tile(const double* x, const double* dz, int samples, double* grad_w) {
    double sum[NI][NO];
    for (int i = 0; i < NI; ++i)
        for (int o = 0; o < NO; ++o) sum[i][o] = grad_w[i * Out + o];
    for (int s = 0; s < samples; ++s) {
        const double* xs = x + s * In;
        const double* dzs = dz + s * Out;
        for (int i = 0; i < NI; ++i) {
            const double xi = xs[i];
            for (int o = 0; o < NO; ++o) sum[i][o] += xi * dzs[o];
        }
    }
    for (int i = 0; i < NI; ++i)
        for (int o = 0; o < NO; ++o) grad_w[i * Out + o] = sum[i][o];
}
// A wide tile (outputs in the vector lanes), compiled by the basic-block vectorizer alone.
template <int NI, int NO, int In, int Out>
PPO_BASIC_BLOCK_VECTORIZER_ONLY void weight_gradient_tile_wide(const double* x, const double* dz, int samples, double* grad_w) {
    weight_gradient_tile<NI, NO, In, Out>(x, dz, samples, grad_w);
}
template <int In, int Out, int NI>
void weight_gradient_rows(const double* x, const double* dz, int samples, double* grad_w) {
    constexpr int NO = std::min(Out, 8 * vector_lanes / NI), whole = Out - Out % NO;
    for (int o = 0; o < whole; o += NO) {
        if constexpr (Out >= 8) weight_gradient_tile_wide<NI, NO, In, Out>(x, dz + o, samples, grad_w + o);
        else weight_gradient_tile<NI, NO, In, Out>(x, dz + o, samples, grad_w + o);
    }
    if constexpr (Out % NO != 0) weight_gradient_tile<NI, Out % NO, In, Out>(x, dz + whole, samples, grad_w + whole);
}
// x is [samples][In], dz [samples][Out], for one chunk of samples (backward_rows takes them so).
constexpr int samples_per_chunk = 16;
template <int In, int Out>
void sum_weight_gradient(const double* x, const double* dz, int samples, double* grad_w) {
    constexpr int NI = Out >= 8 ? std::min(In, 2) : std::min(In, std::max(1, 8 * vector_lanes / Out));
    constexpr int whole_i = In - In % NI;
    for (int i = 0; i < whole_i; i += NI) weight_gradient_rows<In, Out, NI>(x + i, dz, samples, grad_w + i * Out);
    if constexpr (In % NI != 0) weight_gradient_rows<In, Out, In % NI>(x + whole_i, dz, samples, grad_w + whole_i * Out);
}
// The bias gradient of a chunk, db[o] += sum_s dz[s][o], the same way: a block of running sums in
// registers while the samples stream past, each added over the samples in order.
template <int Out>
void sum_bias_gradient(const double* dz, int samples, double* grad_b) {
    constexpr int block = std::min(Out, 8 * vector_lanes);
    for (int o = 0; o < Out; o += block) {
        const int width = std::min(block, Out - o);
        double sum[block];
        for (int k = 0; k < width; ++k) sum[k] = grad_b[o + k];
        for (int s = 0; s < samples; ++s)
            for (int k = 0; k < width; ++k) sum[k] += dz[s * Out + o + k];
        for (int k = 0; k < width; ++k) grad_b[o + k] = sum[k];
    }
}

// The input gradient, fast: each dx[i] is a dot product of row i of W with dz. One running sum
// cannot be vectorized (a compiler may not reorder a floating-point sum), so each row's is split
// into eight partial sums (product k goes to sum k mod 8), one vector, added in a fixed tree at the
// end; and eight rows are done at a time, so that eight vectors of sums are in flight. (A copy of
// W transposed would put dx in the lanes, as the forward's outputs are, with no sums across lanes:
// slower made for each sample, faster made once per minibatch, the next kernel.) A narrow layer,
// or sizes that are not multiples of 8, take the plain loop's order, with the sizes known at
// compile time (a narrow layer's few products per input are then unrolled, and the inputs go side
// by side in the lanes).
template <int In, int Out, bool Add>
void add_input_gradient(const double* w, const double* dz, double* grad_x) {
    if constexpr (In % 8 != 0 || Out % 8 != 0) {
        for (int i = 0; i < In; ++i) {
            double s = 0.0;
            for (int o = 0; o < Out; ++o) s += w[i * Out + o] * dz[o];
            grad_x[i] = Add ? grad_x[i] + s : s;
        }
    } else {
        for (int i = 0; i < In; i += 8) {
            double acc[8][8] = {};
            for (int o = 0; o < Out; o += 8)
                for (int r = 0; r < 8; ++r)
                    for (int k = 0; k < 8; ++k) acc[r][k] += w[(i + r) * Out + o + k] * dz[o + k];
            for (int r = 0; r < 8; ++r) {
                const double* a = acc[r];
                const double s = ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]));
                grad_x[i + r] = Add ? grad_x[i + r] + s : s;
            }
        }
    }
}

// The input gradient of a minibatch, for the minibatch pass (section 3), from W transposed
// (wt[o][i], made once per minibatch): the inputs go side by side in the lanes, as the forward's
// outputs do, and no sum is added across lanes. Each dx[i] is added in add_input_gradient's order
// (partial sum k of the products with o = k mod 8, each in order of o, then the same tree), hence
// sizes that are multiples of 8: the same bits. The partial sums are made one k at a time, for
// Block inputs of S samples at once: S x Block running sums in registers, and each load of wt
// serves S samples.
template <int In, int Out, int Block, int S, bool Add>
void input_gradient_block(const double* wt, const double* dz, double* grad_x) {
    double p[8][S][Block];  // partial sum k of each sample's Block inputs
    for (int k = 0; k < 8; ++k) {
        double acc[S][Block] = {};
        for (int o = k; o < Out; o += 8)
            for (int s = 0; s < S; ++s)
                for (int j = 0; j < Block; ++j) acc[s][j] += wt[o * In + j] * dz[s * Out + o];
        for (int s = 0; s < S; ++s)
            for (int j = 0; j < Block; ++j) p[k][s][j] = acc[s][j];
    }
    for (int s = 0; s < S; ++s)
        for (int j = 0; j < Block; ++j) {
            const double sum = ((p[0][s][j] + p[4][s][j]) + (p[2][s][j] + p[6][s][j])) +
                               ((p[1][s][j] + p[5][s][j]) + (p[3][s][j] + p[7][s][j]));
            double& out = grad_x[s * In + j];
            out = Add ? out + sum : sum;
        }
}
template <int In, int Out, bool Add>
void add_input_gradient_rows(const double* wt, const double* dz_rows, int samples, double* grad_x_rows) {
    static_assert(In % 8 == 0 && Out % 8 == 0, "the split into eight partial sums needs multiples of 8");
    // Two vectors of inputs, and as many samples as make 16 running sums in all.
    constexpr int block = std::min(2 * vector_lanes, 8), group = 16 / block;
    int s = 0;
    for (; s + group <= samples; s += group)
        for (int i = 0; i < In; i += block)
            input_gradient_block<In, Out, block, group, Add>(wt + i, dz_rows + s * Out, grad_x_rows + s * In + i);
    for (; s < samples; ++s)
        for (int i = 0; i < In; i += block)
            input_gradient_block<In, Out, block, 1, Add>(wt + i, dz_rows + s * Out, grad_x_rows + s * In + i);
}

// A narrow layer's input gradient of a minibatch (the logits', the value's), from W transposed as
// above: each dx[i] added in add_input_gradient's plain order (over o), the inputs side by side in
// the lanes. (From W as it is, clang for WebAssembly gathered each pair of products lane by lane.)
template <int In, int Out>
void narrow_input_gradient_rows(const double* wt, const double* dz_rows, int samples, double* grad_x_rows) {
    for (int s = 0; s < samples; ++s) {
        double dz[Out];  // a copy: the compiler then knows the stores to dx leave it alone
        for (int o = 0; o < Out; ++o) dz[o] = dz_rows[s * Out + o];
        double* grad_x = grad_x_rows + s * In;
        for (int i = 0; i < In; ++i) {
            double sum = 0.0;
            for (int o = 0; o < Out; ++o) sum += wt[o * In + i] * dz[o];
            grad_x[i] = sum;
        }
    }
}

// The networks' minibatch passes (section 3): each layer over all the samples, with the kernels above.
// (`inline`, as a member defined inside Mlp would be: g++ then inlines one layer's pass into the next.)
template <int In, int Out, Activation Act, int... Hidden>
struct Mlp<In, Out, Act, Hidden...>::Rows {  // y[l]: layer l's inputs, [sample][widths[l]]; y[num_layers]: outputs
    std::array<AlignedDoubles, num_layers + 1> y, grad;  // grad: d loss / d y, the same shapes
    AlignedDoubles transposed{std::size_t(max_width) * std::size_t(max_width)};  // one layer's W^T
    void reserve(int samples) {
        for (int l = 0; l <= num_layers; ++l) {
            y[std::size_t(l)].grow(std::size_t(samples) * std::size_t(widths[l]));
            grad[std::size_t(l)].grow(std::size_t(samples) * std::size_t(widths[l]));
        }
    }
};
template <int In, int Out, Activation Act, int... Hidden>
template <int L>
inline void Mlp<In, Out, Act, Hidden...>::forward_rows(const double* params, Rows& rows, int samples) {
    constexpr int in = widths[L], out = widths[L + 1];
    const double* w = params + offsets[L];
    const double* x = rows.y[L].data();
    double* y = rows.y[L + 1].data();
    // Each sample's activation right after its sums, while they are in the fastest cache; a narrow
    // layer four samples at a time, except for WebAssembly: the browser's compiler kept those
    // samples' running sums in memory, not in registers, and is faster one sample at a time.
    constexpr int group = out < 8 && !compiled_for_webassembly ? 4 : 1;
    int s = 0;
    for (; s + group <= samples; s += group) {
        if constexpr (group > 1) layer_forward_narrow<in, out, group>(w, w + in * out, x + s * in, y + s * out);
        else layer_forward<in, out>(w, w + in * out, x + s * in, y + s * out);
        activate(layer_activation(L), y + s * out, group * out);
    }
    for (; s < samples; ++s) {
        layer_forward<in, out>(w, w + in * out, x + s * in, y + s * out);
        activate(layer_activation(L), y + s * out, out);
    }
    if constexpr (L + 1 < num_layers) forward_rows<L + 1>(params, rows, samples);
}
template <int In, int Out, Activation Act, int... Hidden>
template <int L>
inline void Mlp<In, Out, Act, Hidden...>::backward_rows(const double* params, double* grads, Rows& rows, int samples) {
    constexpr int in = widths[L], out = widths[L + 1];
    const double* w = params + offsets[L];
    double* grad_w = grads + offsets[L];
    double* grad_b = grad_w + in * out;
    constexpr bool transpose = (in % 8 == 0 && out % 8 == 0) || out < 8;
    double* wt = rows.transposed.data();
    if constexpr (L > 0 && transpose)
        for (int i = 0; i < in; ++i)
            for (int o = 0; o < out; ++o) wt[o * in + i] = w[i * out + o];
    // A chunk of samples at a time through every step of the layer, so that its rows stay in the
    // fastest cache; each gradient is still added over the samples in order.
    for (int first = 0; first < samples; first += samples_per_chunk) {
        const int n = std::min(samples_per_chunk, samples - first);
        double* dz = rows.grad[L + 1].data() + first * out;
        for (int s = 0; s < n; ++s)
            sum_gradient<out>(layer_activation(L), rows.y[L + 1].data() + (first + s) * out, dz + s * out, dz + s * out);
        sum_bias_gradient<out>(dz, n, grad_b);
        if constexpr (L > 0) {  // the first layer's inputs are the observations: no gradient
            double* grad_x = rows.grad[L].data() + first * in;
            if constexpr (out < 8) narrow_input_gradient_rows<in, out>(wt, dz, n, grad_x);
            else if constexpr (transpose) add_input_gradient_rows<in, out, false>(wt, dz, n, grad_x);
            else
                for (int s = 0; s < n; ++s) add_input_gradient<in, out, false>(w, dz + s * out, grad_x + s * in);
        }
        sum_weight_gradient<in, out>(rows.y[L].data() + first * in, dz, n, grad_w);
    }
    if constexpr (L > 0) backward_rows<L - 1>(params, grads, rows, samples);
}

// =================================================================================================
// Appendix F. Orthogonal initialization
// =================================================================================================
// Why it exists: CleanRL's recipe starts from orthogonal weights, PyTorch's orthogonal_, which
// this header cannot call; here it is from its definition, the same matrix on every machine.

// torch.nn.init.orthogonal_(W, gain), which CleanRL's layer_init uses ("The 37 Implementation
// Details of PPO", Huang et al. 2022, detail 2): fill W (rows x cols, PyTorch's [out][in]) with
// standard normals, take the QR decomposition of the tall way round (W itself if rows >= cols,
// else its transpose), keep Q with each column's sign set so that R's diagonal is positive, and
// multiply by the gain. The result has orthonormal columns (rows >= cols: W^T W = gain^2 I) or
// orthonormal rows (rows < cols: W W^T = gain^2 I): every direction of the input is passed on
// with the same length at the start of training, so no layer begins by squashing or blowing up
// what it receives.
//
// The QR here is Gram-Schmidt: each column in turn, minus its components along the columns
// already done, divided by its length. Its R's diagonal is those lengths, positive by
// construction, so its Q is already the sign-corrected one PyTorch computes from LAPACK's
// Householder QR (the QR with a positive diagonal is unique). In floating point Gram-Schmidt
// loses orthogonality when columns are nearly dependent (an error near 1e-16 times the matrix's
// condition number), so the subtraction is done twice: the second pass removes what rounding
// left of the first ("twice is enough", Giraud et al. 2005). tests/networks_test.cpp checks that
// |Q^T Q - I| stays below 1e-14 over random matrices.
// Sums in source order, and of <cmath> only sqrt (correctly rounded by IEEE 754): the same matrix
// on every machine. The normals are Rng::normal's, drawn row after row of W as torch fills it
// (the numbers differ from torch's all the same, since the generator does).
inline void orthogonal_matrix(int rows, int cols, double gain, Rng& rng, double* w) {
    const bool tall = rows >= cols;
    const int m = tall ? rows : cols, n = tall ? cols : rows;  // A is m x n, m >= n
    std::vector<double> a(std::size_t(m) * std::size_t(n));    // column-major: column j at a[j * m]
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const double z = rng.normal();
            if (tall) a[std::size_t(c) * m + r] = z;  // A = W: W's column c is A's column c
            else a[std::size_t(r) * m + c] = z;       // A = W^T: W's row r is A's column r
        }
    auto dot = [&](int j, int k) {
        double s = 0.0;
        for (int i = 0; i < m; ++i) s += a[std::size_t(j) * m + i] * a[std::size_t(k) * m + i];
        return s;
    };
    for (int j = 0; j < n; ++j) {
        double* v = &a[std::size_t(j) * m];
        for (int pass = 0; pass < 2; ++pass)
            for (int k = 0; k < j; ++k) {
                const double r = dot(k, j);  // modified Gram-Schmidt: against v as updated so far
                const double* q = &a[std::size_t(k) * m];
                for (int i = 0; i < m; ++i) v[i] -= r * q[i];
            }
        const double length = std::sqrt(dot(j, j));  // R's diagonal entry: positive
        for (int i = 0; i < m; ++i) v[i] /= length;
    }
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c)
            w[r * cols + c] = gain * (tall ? a[std::size_t(c) * m + r] : a[std::size_t(r) * m + c]);
}

// =================================================================================================
// Appendix G. The environment contract
// =================================================================================================
// Why it exists: a template error deep in the trainer names nothing a learner wrote; these checks
// turn a missing or mistyped member of an environment into one message that names it.

// What the trainer asks of an environment (the "Use" block at the top of this file lists it). Each
// trait below is true when Env has one member with the right type; Check, at the end, asserts them.
// (std::void_t<...> makes a specialization exist only when the expression inside compiles.)
namespace contract {
template <class E, class = void> struct has_name : std::false_type {};
template <class E> struct has_name<E, std::void_t<decltype(E::name)>> : std::is_convertible<decltype(E::name), const char*> {};
template <class E, class = void> struct has_obs_dim : std::false_type {};
template <class E> struct has_obs_dim<E, std::void_t<std::integral_constant<int, E::obs_dim>>> : std::true_type {};
template <class E, class = void> struct has_max_episode_steps : std::false_type {};
template <class E> struct has_max_episode_steps<E, std::void_t<std::integral_constant<int, E::max_episode_steps>>> : std::true_type {};
template <class E, class = void> struct has_solved_return : std::false_type {};
template <class E> struct has_solved_return<E, std::void_t<decltype(E::solved_return)>>
    : std::is_same<std::remove_cv_t<decltype(E::solved_return)>, double> {};
template <class E, class = void> struct has_num_actions : std::false_type {};
template <class E> struct has_num_actions<E, std::void_t<std::integral_constant<int, E::num_actions>>> : std::true_type {};
template <class E, class = void> struct has_action_dim : std::false_type {};
template <class E> struct has_action_dim<E, std::void_t<std::integral_constant<int, E::action_dim>>> : std::true_type {};
template <class E, class = void> struct has_action_bounds : std::false_type {};
template <class E> struct has_action_bounds<E, std::void_t<decltype(E::action_low), decltype(E::action_high)>>
    : std::bool_constant<std::is_same_v<std::remove_cv_t<decltype(E::action_low)>, double> &&
                         std::is_same_v<std::remove_cv_t<decltype(E::action_high)>, double>> {};
// reset(seed) and reset() return the first observation; step(action) returns a StepResult.
template <class E, int D, class = void> struct has_reset : std::false_type {};
template <class E, int D>
struct has_reset<E, D, std::void_t<decltype(std::declval<E&>().reset(std::uint64_t(1))), decltype(std::declval<E&>().reset())>>
    : std::bool_constant<std::is_same_v<decltype(std::declval<E&>().reset(std::uint64_t(1))), std::array<double, D>> &&
                         std::is_same_v<decltype(std::declval<E&>().reset()), std::array<double, D>>> {};
template <class E, int D, class = void> struct has_step : std::false_type {};
template <class E, int D>
struct has_step<E, D, std::void_t<decltype(std::declval<E&>().step(std::declval<const double*>()))>>
    : std::is_same<decltype(std::declval<E&>().step(std::declval<const double*>())), StepResult<D>> {};
template <class E, class = void> struct has_render : std::false_type {};
template <class E> struct has_render<E, std::void_t<decltype(std::declval<const E&>().render())>>
    : std::is_convertible<decltype(std::declval<const E&>().render()), std::string> {};
// Optional, for --replay only: seconds_per_step, svg_scene() and svg_pose() (the Use block).
template <class E, class> struct has_svg_drawing : std::false_type {};  // (`= void`: in the declaration)
template <class E>
struct has_svg_drawing<E, std::void_t<decltype(E::seconds_per_step), decltype(E::svg_scene()), decltype(std::declval<const E&>().svg_pose())>>
    : std::bool_constant<std::is_same_v<std::remove_cv_t<decltype(E::seconds_per_step)>, double> &&
                         std::is_same_v<decltype(E::svg_scene()), SvgScene> &&
                         std::is_same_v<decltype(std::declval<const E&>().svg_pose()), std::vector<double>>> {};

// The checks themselves, in the order a reader would write the members. ConfigChecks reads obs_dim
// through here, where a missing one has a stand-in, so one missing member gives one message.
template <class Env, class Policy>
struct Check {
    static_assert(has_name<Env>::value, "the environment needs `static constexpr const char* name` (shown in the result line)");
    static_assert(has_obs_dim<Env>::value, "the environment needs `static constexpr int obs_dim` (the observation's size)");
    static_assert(has_max_episode_steps<Env>::value, "the environment needs `static constexpr int max_episode_steps` (its time limit)");
    static_assert(has_solved_return<Env>::value, "the environment needs `static constexpr double solved_return` (the threshold for solved)");
    static constexpr int obs_dim = [] { if constexpr (has_obs_dim<Env>::value) return int(Env::obs_dim); else return 1; }();
    static_assert(!has_obs_dim<Env>::value || has_reset<Env, obs_dim>::value,
                  "the environment needs `std::array<double, obs_dim> reset(std::uint64_t seed)` and `reset()` (the first observation)");
    static_assert(!has_obs_dim<Env>::value || has_step<Env, obs_dim>::value, "the environment needs `ppo::StepResult<obs_dim> step(const double* action)`");
    static_assert(has_render<Env>::value, "the environment needs `std::string render() const` (a drawing for --render)");
    static constexpr bool discrete = Policy::discrete;
    static_assert(!discrete || has_num_actions<Env>::value,
                  "a categorical policy needs an environment with `static constexpr int num_actions`");
    static_assert(discrete || has_action_dim<Env>::value, "a Gaussian policy needs an environment with `static constexpr int action_dim`");
    static_assert(discrete || has_action_bounds<Env>::value,
                  "a Gaussian policy needs an environment with `static constexpr double action_low, action_high`");
    static constexpr bool actions_match = [] {
        if constexpr (discrete && has_num_actions<Env>::value) return Env::num_actions == Policy::actor_outputs;
        else if constexpr (!discrete && has_action_dim<Env>::value) return Env::action_dim == Policy::action_size;
        else return true;
    }();
    static_assert(actions_match, "the policy's actions (Categorical<K>, Gaussian<D>) must be the environment's num_actions or action_dim");
    static constexpr bool bounds_ordered = [] {
        if constexpr (!discrete && has_action_bounds<Env>::value) return Env::action_low < Env::action_high;
        else return true;
    }();
    static_assert(bounds_ordered, "the environment's action_low must be below its action_high");
};
}  // namespace contract

}  // namespace ppo

#endif  // PPO_HPP
