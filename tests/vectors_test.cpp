// The reference vectors: Gymnasium's physics and PyTorch's advantages, loss, gradients and Adam,
// checked file by file (see tests/vectors/FORMAT.md). Every file in tests/vectors/ is a test case
// named after it, and so is every file in the folder named by PPO_EXTRA_VECTORS when it is set.
#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "ppo.hpp"
#include "examples/acrobot.hpp"

namespace fs = std::filesystem;

namespace {

// ---- reading a vector file: lines of `key value value ...`, '#' starts a comment ------------------

struct Line {
    std::string key;
    std::vector<std::string> values;
};

std::vector<Line> read_lines(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::vector<Line> lines;
    std::string text;
    while (std::getline(in, text)) {
        std::istringstream words(text);
        Line line;
        if (!(words >> line.key) || line.key[0] == '#') continue;
        for (std::string w; words >> w;) line.values.push_back(w);
        lines.push_back(std::move(line));
    }
    return lines;
}

double number(const std::string& s) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') throw std::runtime_error("not a number: '" + s + "'");
    return v;
}

std::vector<double> numbers(const Line& line) {
    std::vector<double> out;
    for (const std::string& s : line.values) out.push_back(number(s));
    return out;
}

// The files of the .gae and .ppo formats: keys in order, some repeated (one set per update).
struct KeyedFile {
    std::vector<Line> lines;
    std::size_t cursor = 0;

    const Line& find(const std::string& key) const {
        for (const Line& l : lines) if (l.key == key) return l;
        throw std::runtime_error("missing key '" + key + "'");
    }
    std::vector<double> get(const std::string& key) const { return numbers(find(key)); }
    double scalar(const std::string& key) const { return get(key).at(0); }
    std::string word(const std::string& key) const { return find(key).values.at(0); }
    bool has(const std::string& key) const {
        for (const Line& l : lines) if (l.key == key) return true;
        return false;
    }
    // The next occurrence of `key` at or after the cursor (for the per-update blocks).
    std::vector<double> next(const std::string& key) {
        for (std::size_t i = cursor; i < lines.size(); ++i)
            if (lines[i].key == key) { cursor = i + 1; return numbers(lines[i]); }
        throw std::runtime_error("missing key '" + key + "' after line " + std::to_string(cursor));
    }
};

// |actual - expected| within `rel` of |expected|, or of 1 for values near zero.
::testing::AssertionResult close(const char* what, double actual, double expected, double rel) {
    const double tolerance = rel * std::max(1.0, std::abs(expected));
    if (std::abs(actual - expected) <= tolerance) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << what << ": got " << actual << ", expected " << expected
                                         << " (difference " << actual - expected << ", tolerance " << tolerance << ")";
}

void expect_all_close(const std::string& what, const double* actual, const std::vector<double>& expected, double rel) {
    for (std::size_t i = 0; i < expected.size(); ++i)
        EXPECT_TRUE(close((what + "[" + std::to_string(i) + "]").c_str(), actual[i], expected[i], rel));
}

// ---- collecting the files -------------------------------------------------------------------------

struct VectorCase {
    std::string path;
    std::string name;  // the test case's name: the file name, made an identifier
};

std::vector<VectorCase> collect(const std::string& extension) {
    std::vector<VectorCase> cases;
    auto scan = [&](const std::string& dir, const std::string& prefix) {
        if (!fs::is_directory(dir)) return;
        std::vector<fs::path> files;
        for (const auto& entry : fs::directory_iterator(dir))
            if (entry.is_regular_file() && entry.path().extension() == extension) files.push_back(entry.path());
        std::sort(files.begin(), files.end());
        for (const fs::path& p : files) {
            std::string name = prefix + p.stem().string();
            for (char& c : name) if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
            cases.push_back({p.string(), name});
        }
    };
    scan(PPO_VECTORS_DIR, "");
    if (const char* extra = std::getenv("PPO_EXTRA_VECTORS")) scan(extra, "extra_");
    return cases;
}

// Show the path, not gtest's byte dump, when a case is printed.
void PrintTo(const VectorCase& c, std::ostream* os) { *os << c.path; }

std::string case_name(const ::testing::TestParamInfo<VectorCase>& info) { return info.param.name; }

// The folders themselves: the project's must hold every format, and an extra folder that was
// named must exist (a typo would otherwise check nothing and pass).
TEST(VectorFolders, ProjectFolderHoldsEveryFormat) {
    for (const char* ext : {".traj", ".gae", ".ppo"}) {
        int count = 0;
        for (const auto& entry : fs::directory_iterator(PPO_VECTORS_DIR)) count += entry.path().extension() == ext;
        EXPECT_GT(count, 0) << "no " << ext << " file in " << PPO_VECTORS_DIR;
    }
}

TEST(VectorFolders, ExtraFolderExistsWhenNamed) {
    const char* extra = std::getenv("PPO_EXTRA_VECTORS");
    if (!extra) GTEST_SKIP() << "PPO_EXTRA_VECTORS is not set";
    EXPECT_TRUE(fs::is_directory(extra)) << "PPO_EXTRA_VECTORS names " << extra << ", which is not a folder";
}

// ---- *.traj: one Gymnasium episode, checked step by step -------------------------------------------
// Each step starts from the file's previous state (not our own), as FORMAT.md says: a replay from
// `init` alone would drift apart through last-bit differences between numpy's and libm's sine.

template <class Env>
void check_trajectory(const std::vector<Line>& lines) {
    constexpr int state_size = int(std::tuple_size<decltype(Env::state)>::value);
    Env env;
    std::vector<double> previous = numbers(lines.at(0));
    ASSERT_EQ(int(previous.size()), state_size);
    int step_index = 0;
    for (std::size_t i = 1; i < lines.size(); ++i) {
        ASSERT_EQ(lines[i].key, "step");
        const std::vector<double> v = numbers(lines[i]);
        ASSERT_EQ(int(v.size()), 1 + state_size + 3) << "line " << i;
        env.set_state(previous.data());
        env.elapsed_steps = step_index++;
        const auto result = env.step(v.data());
        const std::string at = "step " + std::to_string(step_index);
        for (int k = 0; k < state_size; ++k)
            EXPECT_TRUE(close((at + " state[" + std::to_string(k) + "]").c_str(), env.state[std::size_t(k)], v[std::size_t(1 + k)], 1e-12));
        EXPECT_TRUE(close((at + " reward").c_str(), result.reward, v[std::size_t(1 + state_size)], 1e-12));
        EXPECT_EQ(result.terminated, v[std::size_t(2 + state_size)] != 0.0) << at << " terminated";
        EXPECT_EQ(result.truncated, v[std::size_t(3 + state_size)] != 0.0) << at << " truncated";
        // The observation is rounded to float32, as Gymnasium returns it: a float's 24-bit
        // significand leaves the low 29 bits of a double's zero. (Checked on the bits, because g++
        // 12's vectorizer once dropped exactly this rounding; a float comparison would be dropped too.)
        for (const double o : result.observation)
            if (o != 0.0 && std::abs(o) >= 0x1p-126) {  // normal floats
                EXPECT_EQ(ppo::portable::to_bits(o) & ((std::uint64_t(1) << 29) - 1), 0u) << at << " observation " << o << " is not a float32";
            }
        previous.assign(v.begin() + 1, v.begin() + 1 + state_size);
    }
    EXPECT_GT(step_index, 0) << "the file has no step";
}

// Which environment a .traj file holds. CartPole's and Acrobot's states are both 4 numbers, so
// the size cannot tell; the file says it twice: its header comment names the Gymnasium id
// ("# Acrobot-v1 (pump) from Gymnasium 1.4.0"), and its name starts with the environment's
// (acrobot_pump_1_0.traj). The comment decides; the name is the fallback for a file without one.
std::string environment_of(const std::string& path) {
    const std::vector<std::string> ids{ppo::CartPole::name, ppo::Pendulum::name, ppo::Acrobot::name};
    std::ifstream in(path);
    for (std::string text; std::getline(in, text);) {
        if (text.empty() || text[0] != '#') continue;
        for (const std::string& id : ids)
            if (text.find(id) != std::string::npos) return id;
    }
    std::string file = fs::path(path).filename().string();
    for (char& c : file) c = char(std::tolower(static_cast<unsigned char>(c)));
    for (const std::string& id : ids) {
        std::string prefix = id.substr(0, id.find('-')) + "_";  // "CartPole-v1" -> "cartpole_"
        for (char& c : prefix) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (file.rfind(prefix, 0) == 0) return id;
    }
    return "";
}

class Trajectory : public ::testing::TestWithParam<VectorCase> {};

TEST_P(Trajectory, EveryStepMatchesGymnasium) {
    const std::vector<Line> lines = read_lines(GetParam().path);
    ASSERT_FALSE(lines.empty());
    ASSERT_EQ(lines[0].key, "init");
    const std::string env = environment_of(GetParam().path);
    if (env == ppo::CartPole::name) check_trajectory<ppo::CartPole>(lines);
    else if (env == ppo::Pendulum::name) check_trajectory<ppo::Pendulum>(lines);
    else if (env == ppo::Acrobot::name) check_trajectory<ppo::Acrobot>(lines);
    else FAIL() << "neither the header comment nor the file name says which environment (CartPole-v1, Pendulum-v1, "
                   "Acrobot-v1; files named cartpole_*, pendulum_*, acrobot_*)";
}

INSTANTIATE_TEST_SUITE_P(Files, Trajectory, ::testing::ValuesIn(collect(".traj")), case_name);

// ---- *.gae: advantages and returns over one rollout ------------------------------------------------

class Advantages : public ::testing::TestWithParam<VectorCase> {};

TEST_P(Advantages, MatchTheReferenceRule) {
    const KeyedFile f{read_lines(GetParam().path)};
    const int steps = int(f.scalar("steps"));
    auto flags = [&](const std::string& key) {
        std::vector<std::uint8_t> out;
        for (double v : f.get(key)) out.push_back(v != 0.0);
        return out;
    };
    const std::vector<double> rewards = f.get("rewards"), values = f.get("values"), bootstrap = f.get("bootstrap_values");
    const std::vector<std::uint8_t> terminated = flags("terminated"), truncated = flags("truncated");
    for (const auto* v : {&rewards, &values, &bootstrap}) ASSERT_EQ(int(v->size()), steps);
    ASSERT_EQ(int(terminated.size()), steps);
    ASSERT_EQ(int(truncated.size()), steps);
    std::vector<double> advantages(static_cast<std::size_t>(steps)), returns(static_cast<std::size_t>(steps));
    ppo::compute_advantages(steps, rewards.data(), values.data(), terminated.data(), truncated.data(), bootstrap.data(),
                            f.scalar("last_value"), f.scalar("gamma"), f.scalar("lambda"), advantages.data(), returns.data());
    expect_all_close("advantages", advantages.data(), f.get("expect_advantages"), 1e-12);
    expect_all_close("returns", returns.data(), f.get("expect_returns"), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Files, Advantages, ::testing::ValuesIn(collect(".gae")), case_name);

// ---- *.ppo: a minibatch update, through the real code path -----------------------------------------
// Load the parameters into an ActorCritic, then for each update: loss_and_gradients (the autograd),
// clip_gradients, Adam::step, comparing every number the file gives.

constexpr double ppo_tolerance = 1e-9;  // FORMAT.md: about 1e-9 relative in double precision

template <class Model>
void check_ppo_update(KeyedFile& f) {
    using Policy = typename Model::Policy;
    auto model = std::make_unique<Model>();
    const int batch = int(f.scalar("batch"));
    // The files give each network's parameters in PyTorch's layout (W[out][in]); ours is W[in][out].
    auto load = [&](const std::string& key, int offset, int count, void (*from_torch)(const double*, double*)) {
        const std::vector<double> v = f.get(key);
        ASSERT_EQ(int(v.size()), count) << key;
        if (from_torch) from_torch(v.data(), model->params() + offset);
        else std::copy(v.begin(), v.end(), model->params() + offset);
    };
    load("params_actor", Model::actor_offset, Model::Actor::num_params, Model::Actor::from_torch);
    if (Policy::num_own_params > 0) load("params_log_std", Model::own_offset, Policy::num_own_params, nullptr);
    load("params_critic", Model::critic_offset, Model::Critic::num_params, Model::Critic::from_torch);
    auto in_torch_layout = [](const double* ours, int count, void (*to_torch)(const double*, double*)) {
        std::vector<double> torch(static_cast<std::size_t>(count));
        to_torch(ours, torch.data());
        return torch;
    };

    const std::vector<double> obs = f.get("obs"), actions = f.get("actions"), old_log_probs = f.get("old_logprob"),
                              advantages = f.get("advantages"), returns = f.get("returns"), old_values = f.get("old_values");
    ASSERT_EQ(int(obs.size()), batch * Model::obs_dim);
    ASSERT_EQ(int(actions.size()), batch * Model::action_size);
    for (const auto* v : {&old_log_probs, &advantages, &returns, &old_values}) ASSERT_EQ(int(v->size()), batch);
    std::vector<int> indices(static_cast<std::size_t>(batch));
    for (int i = 0; i < batch; ++i) indices[std::size_t(i)] = i;
    const ppo::Minibatch minibatch{batch, indices.data(), obs.data(), actions.data(), old_log_probs.data(),
                                   advantages.data(), returns.data(), old_values.data()};
    ppo::LossSettings settings;
    settings.clip_range = f.scalar("clip");
    settings.value_coef = f.scalar("vf_coef");
    settings.entropy_coef = f.scalar("ent_coef");
    settings.clip_value_loss = f.scalar("clip_vloss") != 0.0;
    settings.normalize_advantages = f.scalar("norm_adv") != 0.0;
    const double max_grad_norm = f.scalar("max_grad_norm"), lr = f.scalar("lr");
    auto adam = std::make_unique<ppo::Adam<Model::num_params>>();
    adam->eps = f.scalar("adam_eps");

    const int updates = int(f.scalar("updates"));
    ASSERT_GT(updates, 0);
    for (int u = 1; u <= updates; ++u) {
        SCOPED_TRACE("update " + std::to_string(u));
        const ppo::LossStats stats = ppo::loss_and_gradients(*model, minibatch, settings);
        EXPECT_TRUE(close("pg_loss", stats.pg_loss, f.next("expect_pg_loss").at(0), ppo_tolerance));
        EXPECT_TRUE(close("v_loss", stats.v_loss, f.next("expect_v_loss").at(0), ppo_tolerance));
        EXPECT_TRUE(close("entropy", stats.entropy, f.next("expect_entropy").at(0), ppo_tolerance));
        EXPECT_TRUE(close("loss", stats.loss, f.next("expect_loss").at(0), ppo_tolerance));
        EXPECT_TRUE(close("approx_kl", stats.approx_kl, f.next("expect_approx_kl").at(0), ppo_tolerance));
        EXPECT_TRUE(close("clipfrac", stats.clipfrac, f.next("expect_clipfrac").at(0), ppo_tolerance));
        const double expect_norm = f.next("expect_grad_norm").at(0);
        expect_all_close("grad_actor", in_torch_layout(model->grads() + Model::actor_offset, Model::Actor::num_params, Model::Actor::to_torch).data(),
                         f.next("expect_grad_actor"), ppo_tolerance);
        if (Policy::num_own_params > 0)
            expect_all_close("grad_log_std", model->grads() + Model::own_offset, f.next("expect_grad_log_std"), ppo_tolerance);
        expect_all_close("grad_critic", in_torch_layout(model->grads() + Model::critic_offset, Model::Critic::num_params, Model::Critic::to_torch).data(),
                         f.next("expect_grad_critic"), ppo_tolerance);
        const double norm = ppo::clip_gradients(model->grads(), Model::num_params, max_grad_norm);
        EXPECT_TRUE(close("grad_norm", norm, expect_norm, ppo_tolerance));
        adam->step(model->params(), model->grads(), Model::critic_offset, lr, lr);
        expect_all_close("params_actor", in_torch_layout(model->params() + Model::actor_offset, Model::Actor::num_params, Model::Actor::to_torch).data(),
                         f.next("expect_params_actor"), ppo_tolerance);
        if (Policy::num_own_params > 0)
            expect_all_close("params_log_std", model->params() + Model::own_offset, f.next("expect_params_log_std"), ppo_tolerance);
        expect_all_close("params_critic", in_torch_layout(model->params() + Model::critic_offset, Model::Critic::num_params, Model::Critic::to_torch).data(),
                         f.next("expect_params_critic"), ppo_tolerance);
    }
}

// The architectures the reference files use. Sizes are compile-time constants, so each one is
// instantiated here; a file with another architecture fails and says which one to add.
using ppo::Activation;
template <class Policy, int Obs, Activation Act, int... Hidden>
using Arch = ppo::ActorCritic<Policy, ppo::Mlp<Obs, Policy::actor_outputs, Act, Hidden...>, ppo::Mlp<Obs, 1, Act, Hidden...>>;

struct KnownArchitecture {
    std::string description;  // "kind obs_dim [hidden] activation act_dim"
    void (*check)(KeyedFile&);
};

const std::vector<KnownArchitecture>& known_architectures() {
    static const std::vector<KnownArchitecture> known{
        {"discrete 4 [8] relu 2", check_ppo_update<Arch<ppo::Categorical<2>, 4, Activation::Relu, 8>>},
        {"discrete 4 [8 8] tanh 2", check_ppo_update<Arch<ppo::Categorical<2>, 4, Activation::Tanh, 8, 8>>},
        {"discrete 5 [6] tanh 3", check_ppo_update<Arch<ppo::Categorical<3>, 5, Activation::Tanh, 6>>},
        {"continuous 3 [8 8] tanh 1", check_ppo_update<Arch<ppo::Gaussian<1>, 3, Activation::Tanh, 8, 8>>},
        {"continuous 4 [6] relu 2", check_ppo_update<Arch<ppo::Gaussian<2>, 4, Activation::Relu, 6>>},
    };
    return known;
}

class PpoUpdate : public ::testing::TestWithParam<VectorCase> {};

TEST_P(PpoUpdate, LossGradientsAndAdamMatchPyTorch) {
    KeyedFile f{read_lines(GetParam().path)};
    std::string hidden;
    for (const std::string& w : f.find("hidden").values) hidden += (hidden.empty() ? "" : " ") + w;
    const std::string description = f.word("kind") + " " + f.word("obs_dim") + " [" + hidden + "] " +
                                    f.word("activation") + " " + f.word("act_dim");
    for (const KnownArchitecture& arch : known_architectures())
        if (arch.description == description) return arch.check(f);
    std::string list;
    for (const KnownArchitecture& arch : known_architectures()) list += "\n  " + arch.description;
    FAIL() << "architecture '" << description << "' is not instantiated in tests/vectors_test.cpp; known:" << list
           << "\nadd it to known_architectures()";
}

INSTANTIATE_TEST_SUITE_P(Files, PpoUpdate, ::testing::ValuesIn(collect(".ppo")), case_name);

}  // namespace
