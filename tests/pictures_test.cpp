// pictures_test.cpp: the pictures of ppo.hpp appendix B; here --replay, which draws the episode it says
// it draws. (The CSV, the curve and the dashboard are checked through the command line, in
// command_line_test.cpp, and the statistics they hold in training_test.cpp.)
//
// The animated SVG is read back (its <animateTransform> lists, the text strip) and compared, frame
// by frame, with an episode played here independently: the same agent, the same seed as the final
// evaluation's first episode, env.step with the deterministic action. Each frame must be the state
// after that step (cart position and pole angle, pendulum angle, to the printed two decimals), the
// step counter and the return so far; there must be one frame per step, and the animation must
// last steps x the environment's time step (CartPole's tau, Pendulum's dt), so it plays at real time.
#include <gtest/gtest.h>

#include "ppo.hpp"
#include "test_helpers.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using ppo::Activation;
using helpers::read_text;

// test_helpers.hpp's, trained for a tenth of its steps and evaluated on 5 episodes.
struct TinyCartPole : helpers::TinyCartPole {
    static constexpr long long total_steps = 4096;
    static constexpr int periodic_eval_episodes = 5;
};

// Gaussian, normalized observations: the checkpoint's statistics take part in the actions.
struct TinyPendulum : ppo::ContinuousDefaults {
    using Env = ppo::Pendulum;
    using Actor = ppo::Mlp<3, 1, Activation::Relu, 16>;
    using Critic = ppo::Mlp<3, 1, Activation::Relu, 16>;
    using Policy = ppo::Gaussian<1>;
    static constexpr long long total_steps = 2048;
    static constexpr int num_envs = 2, num_steps = 512;
    static constexpr double gamma = 0.9;
    static constexpr int update_epochs = 2, num_minibatches = 4;
    static constexpr bool clip_value_loss = false;
    static constexpr double max_grad_norm = 0.0, learning_rate_actor = 1e-3, learning_rate_critic = 1e-3;
    static constexpr bool anneal_lr = false;
    static constexpr double adam_eps = 1e-8;
    static constexpr bool orthogonal_init = false;
    static constexpr double actor_last_layer_scale = 1.0;
    static constexpr bool scale_actions = true;
    static constexpr int eval_every_updates = 1, periodic_eval_episodes = 1, log_every_episodes = 100;
};

// What each frame must show, computed from the physical state here rather than by svg_pose():
// the moving parts' names, and their numbers (pixels along x, degrees clockwise).
std::vector<std::string> part_names(const ppo::CartPole&) { return {"cart", "pole"}; }
std::vector<double> expected_pose(const ppo::CartPole& env) {
    return {env.state[0] * ppo::CartPole::svg_pixels_per_meter, env.state[2] * 180.0 / ppo::pi};
}
double time_step(const ppo::CartPole&) { return ppo::CartPole::tau; }
std::vector<std::string> part_names(const ppo::Pendulum&) { return {"rod"}; }
std::vector<double> expected_pose(const ppo::Pendulum& env) { return {ppo::Pendulum::angle_normalize(env.state[0]) * 180.0 / ppo::pi}; }
double time_step(const ppo::Pendulum&) { return ppo::Pendulum::dt; }

// The episode, played here: the environment after each step and the return so far.
template <class Config>
ppo::PlayedEpisode<typename Config::Env> play(ppo::Agent<Config>& agent, std::uint64_t seed) {
    using A = ppo::Agent<Config>;
    ppo::PlayedEpisode<typename Config::Env> played;
    typename Config::Env env;
    auto obs = agent.prepare(env.reset(seed), false);
    double total = 0;
    for (;;) {
        std::array<double, A::Model::action_size> action{};
        ppo::deterministic_action(agent.model, obs.data(), action.data());
        const auto to_env = agent.env_action(action.data());
        const auto step = env.step(to_env.data());
        total += step.reward;
        played.after_step.push_back(env);
        played.returns.push_back(total);
        obs = agent.prepare(step.observation, false);
        if (step.terminated || step.truncated) break;
    }
    return played;
}

// The value of attribute `name` in the tag starting at `at` (quoted with ' as the file writes).
std::string attribute(const std::string& svg, std::size_t at, const std::string& name) {
    const std::size_t end = svg.find('>', at);
    const std::size_t start = svg.find(" " + name + "='", at);
    if (start == std::string::npos || start > end) return "";
    const std::size_t from = start + name.size() + 3;
    return svg.substr(from, svg.find('\'', from) - from);
}

std::vector<std::string> split(const std::string& list, char separator) {
    std::vector<std::string> items;
    std::string item;
    std::istringstream in(list);
    while (std::getline(in, item, separator)) items.push_back(item);
    return items;
}

struct Animation {
    std::string initial, type, dur, calc_mode, repeat_count;
    std::vector<std::string> values, key_times;
};

// The animation of the group with id `id`.
Animation animation_of(const std::string& svg, const std::string& id) {
    Animation a;
    const std::size_t group = svg.find("<g id='" + id + "'");
    if (group == std::string::npos) { ADD_FAILURE() << "no group " << id; return a; }
    a.initial = attribute(svg, group, "transform");
    const std::size_t tag = svg.find("<animateTransform", group);
    if (tag != svg.find('>', group) + 1) { ADD_FAILURE() << "group " << id << " is not animated"; return a; }
    a.type = attribute(svg, tag, "type");
    a.dur = attribute(svg, tag, "dur");
    a.calc_mode = attribute(svg, tag, "calcMode");
    a.repeat_count = attribute(svg, tag, "repeatCount");
    a.values = split(attribute(svg, tag, "values"), ';');
    a.key_times = split(attribute(svg, tag, "keyTimes"), ';');
    return a;
}

std::size_t count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

// Every check of the file against the episode played here.
template <class Env>
void expect_replay_of(const std::string& svg, const ppo::PlayedEpisode<Env>& played) {
    const std::size_t frames = played.after_step.size();
    ASSERT_GE(frames, 1u);
    EXPECT_EQ(svg.rfind("<svg xmlns='http://www.w3.org/2000/svg'", 0), 0u) << svg.substr(0, 80);
    EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
    EXPECT_EQ(svg.find("<script"), std::string::npos) << "SMIL only, no script";
    EXPECT_EQ(count(svg, "<g"), count(svg, "</g>")) << "every group is closed";
    EXPECT_LT(svg.size(), 100000u + 200u * frames) << "small: about 100 bytes a step";
    const double seconds = double(frames) * time_step(played.after_step[0]);

    std::vector<std::string> names = part_names(played.after_step[0]);
    names.push_back("labels");
    std::vector<Animation> animations;
    for (const std::string& name : names) {
        SCOPED_TRACE(name);
        const Animation a = animation_of(svg, name);
        EXPECT_EQ(a.calc_mode, "discrete");
        EXPECT_EQ(a.repeat_count, "indefinite");
        // Real time: as long as the episode's steps take, each step a time step.
        double dur = -1;
        char unit = 0;
        EXPECT_EQ(std::sscanf(a.dur.c_str(), "%lf%c", &dur, &unit), 2) << a.dur;
        EXPECT_EQ(unit, 's');
        EXPECT_NEAR(dur, seconds, 1e-5 * seconds) << frames << " steps";
        // One frame per step, frame i from i / frames of the duration on.
        EXPECT_EQ(a.values.size(), frames);
        EXPECT_EQ(a.key_times.size(), frames);
        for (std::size_t i = 0; i < a.key_times.size(); ++i)
            EXPECT_NEAR(std::atof(a.key_times[i].c_str()), double(i) / double(frames), 1e-6) << "keyTimes " << i;
        // Without SMIL, a viewer shows the first frame.
        if (!a.values.empty()) {
            EXPECT_EQ(a.initial, a.type + "(" + a.values[0] + ")");
        }
        animations.push_back(a);
    }
    // The parts move by the state after each step: positions and angles to the printed precision.
    for (std::size_t p = 0; p + 1 < names.size(); ++p) {
        const Animation& a = animations[p];
        for (std::size_t i = 0; i < std::min(frames, a.values.size()); ++i) {
            const double expected = expected_pose(played.after_step[i])[p];
            EXPECT_NEAR(std::atof(a.values[i].c_str()), expected, 0.005 + 1e-9) << names[p] << " at step " << i + 1;
        }
    }
    EXPECT_EQ(animations[0].type, names[0] == "cart" ? "translate" : "rotate");
    if (names[0] == "cart") {
        EXPECT_EQ(animations[1].type, "rotate");
        const std::size_t cart = svg.find("<g id='cart'"), pole = svg.find("<g id='pole'");
        EXPECT_EQ(svg.substr(cart, pole - cart).find("</g>"), std::string::npos) << "the pole rides on the cart";
    }
    // The step counter and the return: line i of the strip, slid into the window at frame i.
    const Animation& labels = animations.back();
    std::size_t at = svg.find("<g id='labels'");
    for (std::size_t i = 0; i < frames; ++i) {
        if (i < labels.values.size()) {
            EXPECT_EQ(labels.values[i], "0 " + std::to_string(-18 * long(i)));
        }
        at = svg.find("<text", at + 1);
        ASSERT_NE(at, std::string::npos) << "no label for step " << i + 1;
        int step = 0, y = 0;
        double total = 0;
        ASSERT_EQ(std::sscanf(svg.c_str() + at, "<text x='10' y='%d'>step %d, return %lf", &y, &step, &total), 3) << svg.substr(at, 60);
        EXPECT_EQ(y, 41 + 18 * int(i));
        EXPECT_EQ(step, int(i) + 1);
        EXPECT_NEAR(total, played.returns[i], 0.05 + 1e-9);
    }
}

class Replay : public helpers::TempDir {
protected:
    // Trains briefly through ppo::run, as the programs do, with --save and --replay; then loads
    // the saved agent and plays the final evaluation's first episode here.
    template <class Config>
    void expect_run_replays_its_first_evaluation_episode(std::uint64_t seed) {
        ppo::Options options;
        options.seed = seed;
        options.quiet = true;
        options.eval_episodes = 3;
        options.save_path = (dir / "agent.ckpt").string();
        options.replay_path = (dir / "replay.svg").string();
        ASSERT_EQ(ppo::run<Config>(options), 0);
        ppo::Agent<Config> agent(seed + 1000);  // other weights, until the checkpoint replaces them
        ASSERT_EQ(int(ppo::load_agent(agent, options.save_path).status), int(ppo::LoadStatus::Ok));
        const auto played = play(agent, ppo::final_evaluation_seed(seed));
        expect_replay_of(read_text(options.replay_path), played);
    }
};

// --live-replay: trained for a whole number of checks (no early stop), the file left after the
// last update is the greedy episode of the final agent from the final evaluation's first start, and
// it changes nothing in training: the same run without it saves the same checkpoint, byte for byte.
TEST_F(Replay, LiveReplayIsTheCurrentPolicysEpisodeAndChangesNothing) {
    using Config = TinyCartPole;
    const std::uint64_t seed = 4;
    ppo::Options options;
    options.seed = seed;
    options.quiet = true;
    options.early_stop = false;
    options.eval_episodes = 2;
    options.steps = ppo::Agent<Config>::batch_size * Config::eval_every_updates * 2;  // updates: two checks' worth
    options.save_path = (dir / "without.ckpt").string();
    ASSERT_EQ(ppo::run<Config>(options), 0);
    options.save_path = (dir / "with.ckpt").string();
    options.live_replay_path = (dir / "live.svg").string();
    ASSERT_EQ(ppo::run<Config>(options), 0);
    EXPECT_EQ(read_text((dir / "with.ckpt").string()), read_text((dir / "without.ckpt").string()))
        << "--live-replay changed the training";
    ppo::Agent<Config> agent(seed + 1000);
    ASSERT_EQ(int(ppo::load_agent(agent, options.save_path).status), int(ppo::LoadStatus::Ok));
    const std::string live = read_text(options.live_replay_path);
    expect_replay_of(live, play(agent, ppo::final_evaluation_seed(seed)));
    EXPECT_NE(live.find("after update " + std::to_string(Config::eval_every_updates * 2)), std::string::npos);
}

// The cadence --help and chapter 4 give: a rewrite after update 1 and after every
// eval_every_updates-th update, and after no other. A run of U updates leaves the file of its last
// rewrite, whose title names its update: for U = 1, 2, ... that is the latest update of the cadence
// up to U, which pins down every rewrite (one after every update, or fewer, would name another).
struct EveryThirdUpdate : TinyCartPole {
    static constexpr int eval_every_updates = 3;
};
TEST_F(Replay, ALiveReplayIsRewrittenAfterUpdateOneAndEveryEvalEveryUpdates) {
    using Config = EveryThirdUpdate;
    const int every = Config::eval_every_updates;
    for (int updates = 1; updates <= 3 * every + 1; ++updates) {
        ppo::Options options;
        options.seed = 4;
        options.quiet = true;
        options.early_stop = false;
        options.eval_episodes = 1;
        options.steps = ppo::Agent<Config>::batch_size * updates;
        options.live_replay_path = (dir / ("live" + std::to_string(updates) + ".svg")).string();
        ASSERT_EQ(ppo::run<Config>(options), 0);
        const int latest = updates < every ? 1 : updates / every * every;
        const std::string live = read_text(options.live_replay_path);
        const std::size_t from = live.find(", after update "), to = live.find("</text>", from);
        const std::string named = from == std::string::npos || to == std::string::npos ? "no title" : live.substr(from, to - from);
        EXPECT_EQ(named, ", after update " + std::to_string(latest)) << "the file left by a run of " << updates << " updates";
    }
}

// A --live-replay that cannot be written (here a folder stands at its name) is reported at each
// rewrite and training goes on, but the run ends with exit status 1, not 0 (issue 20), and trains
// the same agent.
TEST_F(Replay, ALiveReplayThatCannotBeWrittenFailsTheRun) {
    using Config = TinyCartPole;
    ppo::Options options;
    options.seed = 4;
    options.quiet = true;
    options.early_stop = false;
    options.eval_episodes = 2;
    options.steps = ppo::Agent<Config>::batch_size * Config::eval_every_updates;
    options.save_path = (dir / "without.ckpt").string();
    ASSERT_EQ(ppo::run<Config>(options), 0);
    std::filesystem::create_directory(dir / "folder.svg");
    options.save_path = (dir / "with.ckpt").string();
    options.live_replay_path = (dir / "folder.svg").string();
    EXPECT_EQ(ppo::run<Config>(options), 1);
    EXPECT_EQ(read_text((dir / "with.ckpt").string()), read_text((dir / "without.ckpt").string()));
    EXPECT_TRUE(std::filesystem::is_directory(dir / "folder.svg"));
}

TEST_F(Replay, CartPoleFramesAreTheEvaluationEpisodesStates) { expect_run_replays_its_first_evaluation_episode<TinyCartPole>(3); }

TEST_F(Replay, PendulumFramesAreTheEvaluationEpisodesStates) { expect_run_replays_its_first_evaluation_episode<TinyPendulum>(2); }

// An untrained agent's short episode, through evaluate and svg_replay directly: a pole that falls
// after a few steps gives a few frames and a short duration.
TEST_F(Replay, AShortEpisodeGivesAShortAnimation) {
    ppo::Agent<TinyCartPole> agent(5);
    ppo::PlayedEpisode<ppo::CartPole> recorded;
    ppo::evaluate(agent, 2, 77, false, &recorded);
    const auto played = play(agent, 77);
    ASSERT_LT(played.after_step.size(), 100u) << "an untrained agent should drop the pole soon";
    EXPECT_EQ(recorded.after_step.size(), played.after_step.size()) << "only the first episode is kept";
    expect_replay_of(ppo::svg_replay(ppo::replay_frames(recorded), "test"), played);
}

// An environment without the drawing members keeps the rest of the contract: --replay is refused
// (exit 2) before any training, and nothing is written.
struct Undrawn : ppo::CartPole {
    static constexpr const char* name = "Undrawn";
    static constexpr int seconds_per_step = 0;  // hides CartPole's: not a drawing (svg_scene() is still there)
};
struct UndrawnConfig : TinyCartPole {
    using Env = Undrawn;
};
static_assert(ppo::contract::has_svg_drawing<ppo::CartPole>::value && ppo::contract::has_svg_drawing<ppo::Pendulum>::value);

TEST_F(Replay, AnEnvironmentWithoutADrawingRefusesReplayBeforeTraining) {
    ppo::Options options;
    options.quiet = true;
    options.replay_path = (dir / "replay.svg").string();
    testing::internal::CaptureStderr();
    EXPECT_EQ(ppo::run<UndrawnConfig>(options), 2);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("Undrawn has no SVG drawing"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(options.replay_path));
}

}  // namespace
