// pictures_test.cpp: the pictures of tools/ppo_tools.hpp section 2. First --replay, which draws the episode it
// says it draws; then the training curve (--plot) and the dashboard (--dashboard), read at a glance.
// (Their CSVs are checked through the command line, in command_line_test.cpp, and the statistics
// they hold in training_test.cpp.)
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

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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
ppo::PlayedEpisode<typename Config::Env> play(ppo_test::Agent<Config>& agent, std::uint64_t seed) {
    using A = ppo_test::Agent<Config>;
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
        ppo_test::Agent<Config> agent(seed + 1000);  // other weights, until the checkpoint replaces them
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
    options.steps = ppo_test::Agent<Config>::batch_size * Config::eval_every_updates * 2;  // updates: two checks' worth
    options.save_path = (dir / "without.ckpt").string();
    ASSERT_EQ(ppo::run<Config>(options), 0);
    options.save_path = (dir / "with.ckpt").string();
    options.live_replay_path = (dir / "live.svg").string();
    ASSERT_EQ(ppo::run<Config>(options), 0);
    EXPECT_EQ(read_text((dir / "with.ckpt").string()), read_text((dir / "without.ckpt").string()))
        << "--live-replay changed the training";
    ppo_test::Agent<Config> agent(seed + 1000);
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
        options.steps = ppo_test::Agent<Config>::batch_size * updates;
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
    options.steps = ppo_test::Agent<Config>::batch_size * Config::eval_every_updates;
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
    ppo_test::Agent<TinyCartPole> agent(5);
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

// ---- the curve and the dashboard: every label inside its panel, off the data, with its sign ----
// The SVG is read back here: its <svg> viewports (the picture, and each dashboard panel inside
// it), and in each one its labels, lines and points. A label must lie inside its viewport (a
// browser cuts off what falls outside, and a cut "-1.26e+03" reads 1.26e+03), must not overlap
// another label or the data, and a negative value's label must show its minus sign. The pictures
// are drawn from a made-up run with negative returns like Pendulum's, and the ones in
// tutorial/figures/ are read as they are.
namespace labels {  // apart from the replay's helpers above: some names are the same

// A label's box is estimated from its position, font size and characters, and the estimate must
// never be smaller than the drawn text in the sans-serif fonts that viewers pick. Each character
// counts as wide as the widest of its class in DejaVu Sans Bold (most Linux systems' sans-serif;
// its bold face is wider than its regular one, and Arial and Helvetica are narrower): narrow
// punctuation and i, j, l, f, t, r half an em, m, w, M, W, % and @ 1.15 em, other capitals and
// symbols 0.9 em, the rest (lower case, digits) 0.72 em. Vertically the box runs from a whole em
// above the baseline to a quarter em below it (the font's ascent and descent are less).
double ems_of(char c) {
    if (c != '\0' && std::strchr(" !'(),-./:;I[\\]fijlrt|", c)) return 0.5;
    if (c != '\0' && std::strchr("%@MWmw", c)) return 1.15;
    if ((c >= 'A' && c <= 'Z') || (c != '\0' && std::strchr("#&+<=>^~", c))) return 0.9;
    if (static_cast<unsigned char>(c) >= 0x80) return 1.15;
    return 0.72;
}

struct Box {
    double x0, y0, x1, y1;
    bool overlaps(const Box& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
};

struct Label {
    std::string text;
    double x, y, size;
    std::string anchor;
    Box box, first;  // the whole label, and its first character
    bool is_number;
    double value;
};

struct Viewport {
    double x, y, w, h;
    std::vector<Label> labels;
    std::vector<std::vector<std::pair<double, double>>> lines;  // polylines, in the viewport's coordinates
    std::vector<bool> dashed;                                    // each polyline's
    std::vector<Box> points;                                     // circles
    std::vector<double> dashed_levels;                           // the y of each dashed horizontal <line>
    std::string title() const { return labels.empty() ? "" : labels.front().text; }
};

std::string attribute(const std::string& tag, const std::string& name) {
    const std::size_t at = tag.find(" " + name + "=\"");
    if (at == std::string::npos) return "";
    const std::size_t from = at + name.size() + 3;
    return tag.substr(from, tag.find('"', from) - from);
}

double number(const std::string& tag, const std::string& name) { return std::atof(attribute(tag, name).c_str()); }

// Markup removed, entities made one character.
std::string plain_text(const std::string& inner) {
    std::string text;
    for (std::size_t i = 0; i < inner.size(); ++i) {
        if (inner[i] == '<') {
            i = inner.find('>', i);
        } else if (inner[i] == '&') {
            i = inner.find(';', i);
            text += '&';
        } else {
            text += inner[i];
        }
        if (i == std::string::npos) break;
    }
    return text;
}

// The viewports of an SVG, the picture first. Font size and anchor are inherited from the
// enclosing <svg> and <g> elements, as SVG does.
std::vector<Viewport> read_svg(const std::string& svg) {
    std::vector<Viewport> views;
    struct Open { std::string name; double size; std::string anchor; std::size_t view; };
    std::vector<Open> open{{"", 16, "start", 0}};
    for (std::size_t at = svg.find('<'); at != std::string::npos; at = svg.find('<', at + 1)) {
        const std::size_t end = svg.find('>', at);
        if (end == std::string::npos) { ADD_FAILURE() << "an unclosed tag at " << at; break; }
        const std::string tag = svg.substr(at, end - at + 1);
        const bool closing = tag[1] == '/', empty = tag[tag.size() - 2] == '/';
        const std::size_t from = closing ? 2 : 1;
        const std::string name = tag.substr(from, tag.find_first_of(" />", from) - from);
        if (closing) {
            if (open.size() < 2 || open.back().name != name) { ADD_FAILURE() << "</" << name << "> closes nothing open"; break; }
            open.pop_back();
            continue;
        }
        Open here = open.back();
        here.name = name;
        if (!attribute(tag, "font-size").empty()) here.size = number(tag, "font-size");
        if (!attribute(tag, "text-anchor").empty()) here.anchor = attribute(tag, "text-anchor");
        if (name == "svg") {
            const double w = number(tag, "width"), h = number(tag, "height");
            if (views.empty()) {
                views.push_back({0, 0, w, h, {}, {}, {}, {}, {}});
            } else {
                const Viewport& parent = views[open.back().view];
                views.push_back({parent.x + number(tag, "x"), parent.y + number(tag, "y"), w, h, {}, {}, {}, {}, {}});
            }
            here.view = views.size() - 1;
        }
        if (views.empty()) continue;
        Viewport& view = views[here.view];
        if (name == "text") {
            const std::size_t close = svg.find("</text>", end);
            Label label{plain_text(svg.substr(end + 1, close - end - 1)), number(tag, "x"), number(tag, "y"), here.size, here.anchor,
                        {}, {}, false, 0};
            double width = 0;
            for (char c : label.text) width += ems_of(c) * label.size;
            const double start = label.anchor == "middle" ? label.x - width / 2 : label.anchor == "end" ? label.x - width : label.x;
            const double above = label.size, below = 0.25 * label.size;
            label.box = {start, label.y - above, start + width, label.y + below};
            label.first = {start, label.y - above, start + (label.text.empty() ? 0 : ems_of(label.text[0]) * label.size), label.y + below};
            const std::string transform = attribute(tag, "transform");
            if (!transform.empty()) {
                // Only the y axis' title is turned: a quarter turn back about its own anchor.
                double angle = 0, cx = 0, cy = 0;
                EXPECT_EQ(std::sscanf(transform.c_str(), "rotate(%lf %lf %lf)", &angle, &cx, &cy), 3) << transform;
                EXPECT_TRUE(angle == -90 && cx == label.x && cy == label.y) << transform;
                auto turn = [&](const Box& b) { return Box{cx + (b.y0 - cy), cy - (b.x1 - cx), cx + (b.y1 - cy), cy - (b.x0 - cx)}; };
                label.box = turn(label.box);
                label.first = turn(label.first);
            }
            char* rest = nullptr;
            label.value = std::strtod(label.text.c_str(), &rest);
            label.is_number = !label.text.empty() && *rest == '\0';
            view.labels.push_back(label);
            at = close;
            continue;
        }
        if (name == "polyline") {
            std::istringstream points(attribute(tag, "points"));
            std::vector<std::pair<double, double>> line;
            double px = 0, py = 0;
            char comma = 0;
            while (points >> px >> comma >> py) line.emplace_back(px, py);
            view.lines.push_back(line);
            view.dashed.push_back(!attribute(tag, "stroke-dasharray").empty());
        }
        if (name == "circle") {
            const double cx = number(tag, "cx"), cy = number(tag, "cy"), r = number(tag, "r");
            view.points.push_back({cx - r, cy - r, cx + r, cy + r});
        }
        if (name == "line" && !attribute(tag, "stroke-dasharray").empty() && number(tag, "y1") == number(tag, "y2"))
            view.dashed_levels.push_back(number(tag, "y1"));
        if (!empty) open.push_back(here);
    }
    EXPECT_EQ(open.size(), 1u) << "every element is closed";
    return views;
}

// Does the segment from a to b pass through the box? (Cut it to the box's slab in x, then in y.)
bool crosses(std::pair<double, double> a, std::pair<double, double> b, const Box& box) {
    double t0 = 0, t1 = 1;
    const double d[2] = {b.first - a.first, b.second - a.second}, p[2] = {a.first, a.second};
    const double lo[2] = {box.x0, box.y0}, hi[2] = {box.x1, box.y1};
    for (int k = 0; k < 2; ++k) {
        if (d[k] == 0) {
            if (p[k] < lo[k] || p[k] > hi[k]) return false;
            continue;
        }
        double u0 = (lo[k] - p[k]) / d[k], u1 = (hi[k] - p[k]) / d[k];
        if (u0 > u1) std::swap(u0, u1);
        t0 = std::max(t0, u0);
        t1 = std::min(t1, u1);
        if (t0 > t1) return false;
    }
    return true;
}

bool inside(const Box& b, double w, double h) { return b.x0 >= 0 && b.y0 >= 0 && b.x1 <= w && b.y1 <= h; }

// Every label inside its viewport and the picture, clear of the other labels and of the data; a
// negative number's minus sign inside too.
void expect_readable(const std::string& svg, const std::string& name) {
    const std::vector<Viewport> views = read_svg(svg);
    ASSERT_FALSE(views.empty()) << name;
    const Viewport& picture = views[0];
    for (const Viewport& view : views) {
        EXPECT_TRUE(view.x >= 0 && view.y >= 0 && view.x + view.w <= picture.w && view.y + view.h <= picture.h)
            << name << ": a panel outside the picture, at " << view.x << "," << view.y;
        for (std::size_t i = 0; i < view.labels.size(); ++i) {
            const Label& label = view.labels[i];
            const Box& b = label.box;
            EXPECT_TRUE(inside(b, view.w, view.h)) << name << ": \"" << label.text << "\" runs out of its panel \"" << view.title()
                                                   << "\" (" << view.w << "x" << view.h << "): x " << b.x0 << " to " << b.x1
                                                   << ", y " << b.y0 << " to " << b.y1;
            if (label.is_number && label.value < 0) {
                EXPECT_TRUE(label.text[0] == '-' && inside(label.first, view.w, view.h))
                    << name << ": the minus sign of " << label.text << " (panel \"" << view.title() << "\") is cut off: it starts at x "
                    << label.first.x0;
            }
            for (std::size_t j = 0; j < i; ++j)
                EXPECT_FALSE(b.overlaps(view.labels[j].box))
                    << name << ": \"" << label.text << "\" overlaps \"" << view.labels[j].text << "\" in panel \"" << view.title() << "\"";
            for (const auto& line : view.lines)
                for (std::size_t k = 1; k < line.size(); ++k)
                    if (crosses(line[k - 1], line[k], b)) {
                        ADD_FAILURE() << name << ": the data runs through \"" << label.text << "\" in panel \"" << view.title() << "\", at "
                                      << line[k].first << "," << line[k].second;
                        break;
                    }
            for (const Box& point : view.points)
                EXPECT_FALSE(b.overlaps(point)) << name << ": a point lies on \"" << label.text << "\"";
        }
    }
}

// The numbers of a viewport with this anchor: its values' labels ("end", top to bottom) or its
// steps' labels ("middle", left to right).
std::vector<Label> numbers_anchored(const Viewport& view, const std::string& anchor) {
    std::vector<Label> out;
    for (const Label& label : view.labels)
        if (label.is_number && label.anchor == anchor) out.push_back(label);
    std::sort(out.begin(), out.end(), [](const Label& a, const Label& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
    return out;
}

// A made-up run: returns from -1300 up to about -150 (Pendulum's range), and statistics that cross 0,
// span many powers of ten, or coincide.
ppo::TrainResult negative_run() {
    ppo::TrainResult r;
    for (int i = 0; i < 100; ++i) r.curve.push_back({200LL * (i + 1), i, -1260.0 + 11.1 * i + (i % 3 == 0 ? -40.0 : 25.0)});
    for (int k = 1; k <= 10; ++k) r.evaluations.push_back({2000LL * k, k, -1200.0 + 100.0 * k, 50.0});
    for (int u = 1; u <= 10; ++u) {
        ppo::UpdateRecord rec{};
        rec.update = u;
        rec.env_steps = 2048LL * u;
        rec.learning_rate_actor = rec.learning_rate_critic = 1e-3 * (1.0 - (u - 1) / 10.0);
        rec.stats.pg_loss = 0.01 * std::sin(u);                       // both signs
        rec.stats.v_loss = std::pow(10.0, 1.0 - 0.5 * u);             // 10 down to 1e-4
        rec.stats.entropy = -1.08 - 0.004 * u;                        // negative and nearly flat
        rec.stats.approx_kl = u == 8 ? 5.38e5 : u == 1 ? 4994 : 0.02; // a blow-up among small values
        rec.stats.old_approx_kl = u % 2 ? -0.01 : 0.03;
        rec.stats.clipfrac = u == 1 ? 0.0 : 0.98 / u;
        rec.explained_variance = u == 1 ? -64.6 : 1.0 - 1.0 / u;
        rec.grad_norm = 0.5 + u;
        rec.policy_std = 0.08;
        rec.mean_value = -3.0 + 0.2 * u;
        rec.mean_return = -3.0 + 0.21 * u;
        r.update_log.push_back(rec);
    }
    return r;
}

const Viewport* panel_titled(const std::vector<Viewport>& views, const std::string& start) {
    for (std::size_t i = 1; i < views.size(); ++i)
        if (views[i].title().rfind(start, 0) == 0) return &views[i];
    return nullptr;
}

TEST(Pictures, ADashboardOfNegativeReturnsKeepsEveryLabelInItsPanelAndEveryMinusSign) {
    const ppo::TrainResult run = negative_run();
    const std::string svg = ppo::svg_dashboard(run, -200, true, 0.0, "PPO on Pendulum-v1, seed 1");
    expect_readable(svg, "the dashboard");
    const std::vector<Viewport> views = read_svg(svg);
    ASSERT_EQ(views.size(), 1u + 12u) << "the picture, the return and 11 statistics (with policy std: Gaussian)";
    for (std::size_t i = 1; i < views.size(); ++i) {
        const std::vector<Label> y = numbers_anchored(views[i], "end"), x = numbers_anchored(views[i], "middle");
        EXPECT_GE(y.size(), 3u) << views[i].title();
        EXPECT_LE(y.size(), 5u) << views[i].title();
        // The values' labels, top to bottom, fall; so they cannot have lost a sign (-1260 drawn as 1260).
        for (std::size_t k = 1; k < y.size(); ++k) EXPECT_LT(y[k].value, y[k - 1].value) << views[i].title() << ": " << y[k].text;
        EXPECT_GE(x.size(), 2u) << views[i].title() << ": steps on the x axis";
        for (std::size_t k = 0; k < x.size(); ++k) {
            EXPECT_GE(x[k].value, 0) << views[i].title();
            EXPECT_LE(x[k].value, 20480) << views[i].title() << ": the last update is at 20480 steps";
        }
    }
    const Viewport* returns = panel_titled(views, "return");
    ASSERT_NE(returns, nullptr);
    const std::vector<Label> y = numbers_anchored(*returns, "end");
    ASSERT_FALSE(y.empty());
    EXPECT_LE(y.back().value, -1260 - 40) << "the lowest label, " << y.back().text << ", is above the lowest return";
    EXPECT_EQ(y.back().text[0], '-') << y.back().text;
    // A log axis, said on the panel, where the values span more than 100x; a linear one elsewhere.
    for (const char* title : {"v_loss", "approx_kl"}) {
        const Viewport* view = panel_titled(views, title);
        ASSERT_NE(view, nullptr) << title;
        bool said = false;
        for (const Label& label : view->labels) said = said || label.text == "log scale";
        EXPECT_TRUE(said) << title;
        const std::vector<Label> ticks = numbers_anchored(*view, "end");
        for (std::size_t k = 1; k < ticks.size(); ++k) EXPECT_GE(ticks[k - 1].value / ticks[k].value, 10.0) << title << " " << ticks[k].text;
    }
    for (const char* title : {"pg_loss", "entropy", "clipfrac", "policy std"}) {
        const Viewport* view = panel_titled(views, title);
        ASSERT_NE(view, nullptr) << title;
        for (const Label& label : view->labels) EXPECT_NE(label.text, "log scale") << title;
    }
    // A dashed zero line where 0 is inside, at the level of the label that reads 0.
    for (const char* title : {"pg_loss", "old_approx_kl", "explained_variance"}) {
        const Viewport* view = panel_titled(views, title);
        ASSERT_NE(view, nullptr) << title;
        bool labelled = false;
        for (const Label& label : numbers_anchored(*view, "end"))
            if (label.value == 0)
                for (double level : view->dashed_levels) labelled = labelled || std::abs(level - (label.y - 3.5)) < 1;
        EXPECT_TRUE(labelled) << title << ": no dashed line at its 0 label";
    }
    // The actor's and the critic's learning rates are the same: the one drawn on top is dashed.
    const Viewport* rates = panel_titled(views, "learning rate");
    ASSERT_NE(rates, nullptr);
    ASSERT_EQ(rates->lines.size(), 2u);
    EXPECT_FALSE(rates->dashed[0]);
    EXPECT_TRUE(rates->dashed[1]) << "the actor's line would hide the critic's";
}

TEST(Pictures, TheCurveOfNegativeReturnsKeepsItsLabelsOffTheData) {
    ppo::TrainResult run = negative_run();
    // The return reaches the threshold at the right edge, where a label on the threshold line sat.
    run.curve.push_back({20480, 100, -150});
    run.evaluations.push_back({20480, 11, -150, 10});
    const std::string svg = ppo::svg_plot(run, -200, "PPO on Pendulum-v1, seed 1");
    expect_readable(svg, "the curve");
    const std::vector<Viewport> views = read_svg(svg);
    ASSERT_EQ(views.size(), 1u);
    const std::vector<Label> y = numbers_anchored(views[0], "end");
    ASSERT_GE(y.size(), 3u);
    for (std::size_t k = 1; k < y.size(); ++k) EXPECT_LT(y[k].value, y[k - 1].value) << y[k].text;
    EXPECT_LE(y.back().value, -1000) << y.back().text;
    bool solved = false;
    for (const Label& label : views[0].labels) solved = solved || label.text == "solved: -200";
    EXPECT_TRUE(solved) << "the threshold is named, with its sign";
}

// A title is text, whatever it holds: &, < and > become entities, so the file stays XML (an
// environment may be named "Cart & Pole <v1>"), and a long one is written whole, not cut at the
// length of a formatting buffer, in each of the three pictures.
TEST(Pictures, ATitleIsWrittenWholeAndEscapedInEveryPicture) {
    const std::string tail(600, 'x');
    const std::string title = "PPO on Cart & Pole <v1>, " + tail;
    const std::string written = "PPO on Cart &amp; Pole &lt;v1&gt;, " + tail;
    ppo_test::Agent<TinyCartPole> agent(5);
    ppo::PlayedEpisode<ppo::CartPole> recorded;
    ppo::evaluate(agent, 1, 77, false, &recorded);
    const ppo::TrainResult run = negative_run();
    const std::vector<std::pair<std::string, std::string>> pictures{
        {"the curve", ppo::svg_plot(run, -200, title)},
        {"the dashboard", ppo::svg_dashboard(run, -200, true, 0.0, title)},
        {"the replay", ppo::svg_replay(ppo::replay_frames(recorded), title)}};
    for (const auto& [name, svg] : pictures) {
        EXPECT_NE(svg.find(written), std::string::npos) << name << ": the title is not there whole and escaped";
        EXPECT_EQ(svg.find("<v1>"), std::string::npos) << name << ": a < of the title is left as markup";
        EXPECT_EQ(svg.find("Cart & Pole"), std::string::npos) << name << ": an & of the title is left bare";
        EXPECT_EQ(svg.compare(svg.size() - 7, 7, "</svg>\n"), 0) << name << ": the file does not end as an SVG";
    }
}

// Is `s` well-formed XML text, character by character: strict UTF-8, only characters XML allows
// (tab, newline, return, and from space on, but surrogates and U+FFFE, U+FFFF), no '<' but the tags'
// and no '&' but an entity's? (Tags are checked only for their '<'; the tests' SVGs have no others.)
bool valid_xml_characters(const std::string& s) {
    for (std::size_t i = 0; i < s.size();) {
        const unsigned char c = static_cast<unsigned char>(s[i]);
        if (c == '&') {
            static const char* const entities[] = {"&amp;", "&lt;", "&gt;", "&apos;", "&quot;"};
            bool entity = false;
            for (const char* e : entities) entity = entity || s.compare(i, std::strlen(e), e) == 0;
            if (!entity) return false;
            ++i;
            continue;
        }
        if (c < 0x80) {
            if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') return false;
            ++i;
            continue;
        }
        const int n = c >= 0xC2 && c <= 0xDF ? 2 : c >= 0xE0 && c <= 0xEF ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
        if (n == 0 || i + std::size_t(n) > s.size()) return false;
        std::uint32_t code = n == 2 ? c & 0x1Fu : n == 3 ? c & 0x0Fu : c & 0x07u;
        for (int k = 1; k < n; ++k) {
            const unsigned char next = static_cast<unsigned char>(s[i + std::size_t(k)]);
            if ((next & 0xC0) != 0x80) return false;
            code = (code << 6) | (next & 0x3Fu);
        }
        if ((n == 3 && code < 0x800) || (n == 4 && (code < 0x10000 || code > 0x10FFFF)) || (code >= 0xD800 && code <= 0xDFFF) ||
            code == 0xFFFE || code == 0xFFFF)
            return false;
        i += std::size_t(n);
    }
    return true;
}

// A title (a file's name, in --graph's) may hold any bytes: every picture stays well formed, and the
// bytes that cannot be text are written as visible \xHH (was: only & < > were escaped).
TEST(Pictures, ATitleOfAnyBytesKeepsEveryPictureWellFormed) {
    EXPECT_EQ(ppo::svg_escaped("bad\xff.ckpt"), "bad\\xFF.ckpt");
    EXPECT_EQ(ppo::svg_escaped(std::string("a\x01\n\x7f", 4) + "b"), "a\\x01\\x0A\\x7Fb");
    EXPECT_EQ(ppo::svg_escaped("caf\xc3\xa9 \xe2\x82\xac"), "caf\xc3\xa9 \xe2\x82\xac") << "well-formed UTF-8 stays";
    EXPECT_EQ(ppo::svg_escaped("\xc0\xaf"), "\\xC0\\xAF") << "an overlong '/'";
    EXPECT_EQ(ppo::svg_escaped("\xed\xa0\x80"), "\\xED\\xA0\\x80") << "a surrogate";
    EXPECT_EQ(ppo::svg_escaped("\xe2\x82"), "\\xE2\\x82") << "a sequence cut short";
    EXPECT_EQ(ppo::svg_escaped("it's \"q\""), "it's \"q\"") << "quotes are text in an element";
    std::string every_byte;
    for (int b = 1; b < 256; ++b) every_byte += char(b);
    ppo_test::Agent<TinyCartPole> agent(5);
    ppo::PlayedEpisode<ppo::CartPole> recorded;
    ppo::evaluate(agent, 1, 77, false, &recorded);
    const ppo::TrainResult run = negative_run();
    for (const std::string& title : {std::string("bad\xff\x01.ckpt"), every_byte, std::string("\xf4\x90\x80\x80 \xef\xbf\xbe")}) {
        const std::vector<std::pair<std::string, std::string>> pictures{
            {"the curve", ppo::svg_plot(run, -200, title)},
            {"the dashboard", ppo::svg_dashboard(run, -200, true, 0.0, title)},
            {"the replay", ppo::svg_replay(ppo::replay_frames(recorded), title)}};
        for (const auto& [name, svg] : pictures) EXPECT_TRUE(valid_xml_characters(svg)) << name << " of a title of " << title.size() << " bytes";
    }
}

// The figures the README and the chapters show, as `make figures` drew them.
TEST(Pictures, TheTutorialsFiguresKeepEveryLabelInItsPanelAndOffTheData) {
    for (const char* name : {"cartpole.svg", "pendulum.svg", "cartpole_dashboard.svg", "pendulum_dashboard.svg", "diag_lr.svg", "diag_clip.svg",
                             "diag_entropy.svg", "diag_critic.svg", "diag_no_norm.svg", "diag_truncation.svg"}) {
        std::ifstream in(std::string(PPO_SOURCE_DIR) + "/tutorial/figures/" + name, std::ios::binary);
        ASSERT_TRUE(in.good()) << name;
        std::ostringstream text;
        text << in.rdbuf();
        expect_readable(text.str(), name);
    }
}

// ---- the dashboard as a learner reads it (issue 30): the x axis named, one format per axis ----

// The dashboards of tutorial/figures/, and whether their run clips the gradient (CartPole's
// max_grad_norm 0.5; Pendulum's 0).
const std::vector<std::pair<std::string, bool>> dashboard_figures{
    {"cartpole_dashboard.svg", true}, {"pendulum_dashboard.svg", false}, {"diag_lr.svg", false},      {"diag_clip.svg", true},
    {"diag_entropy.svg", false},      {"diag_critic.svg", true},         {"diag_no_norm.svg", false}, {"diag_truncation.svg", true}};

std::string figure(const std::string& name) { return read_text(std::string(PPO_SOURCE_DIR) + "/tutorial/figures/" + name); }

// A made-up run whose axes need small numbers: learning rates annealed from 1.04e-3 to 9.05e-4 (ticks
// 9.0e-4 to 1.05e-3, whose digits differed), a clip fraction from 0 to 1.5e-4, and log axes from
// 1e-5 to 0.1 and from 0.01 to 1e6 (powers of ten written out beside exponents).
ppo::TrainResult small_numbers_run() {
    ppo::TrainResult r = negative_run();
    for (std::size_t u = 0; u < r.update_log.size(); ++u) {
        ppo::UpdateRecord& rec = r.update_log[u];
        rec.learning_rate_actor = rec.learning_rate_critic = 1.04e-3 - 1.5e-5 * double(u);
        rec.stats.clipfrac = 1.5e-5 * double(u + 1);
        rec.stats.v_loss = std::pow(10.0, -5.0 + 0.35 * double(u));
        rec.stats.approx_kl = std::pow(10.0, -2.0 + 0.8 * double(u));
    }
    return r;
}

// Every panel names its x axis, under its steps' labels: environment steps, what each update's
// point is placed at (UpdateRecord::env_steps).
void expect_x_axis_named(const std::string& svg, const std::string& name) {
    const std::vector<Viewport> views = read_svg(svg);
    ASSERT_GT(views.size(), 10u) << name;
    for (std::size_t i = 1; i < views.size(); ++i) {
        const Label* axis = nullptr;
        for (const Label& label : views[i].labels) if (label.text == "environment steps") axis = &label;
        ASSERT_NE(axis, nullptr) << name << ": panel \"" << views[i].title() << "\" does not name its x axis";
        EXPECT_EQ(axis->anchor, "middle") << name;
        for (const Label& step : numbers_anchored(views[i], "middle")) EXPECT_GT(axis->y, step.y) << name << ": above the steps' labels";
    }
}

TEST(Pictures, EveryDashboardPanelNamesItsXAxis) {
    expect_x_axis_named(ppo::svg_dashboard(negative_run(), -200, true, 0.0, "PPO on Pendulum-v1, seed 1"), "the made-up run");
    for (const auto& [name, clips] : dashboard_figures) expect_x_axis_named(figure(name), name);
}

// One axis, one format: every tick but 0 with an exponent or every one without; with one, the same
// digits after the mantissa's point (9.00e-4, 9.50e-4, 1.00e-3, not 9.0e-4 beside 1.00e-3); without,
// the same decimals on a linear axis, and on a log axis powers of ten, each one digit (0.01, 0.1, 1).
void expect_one_format_per_axis(const std::string& svg, const std::string& name) {
    const std::vector<Viewport> views = read_svg(svg);
    for (const Viewport& view : views) {
        bool log = false;
        for (const Label& label : view.labels) log = log || label.text == "log scale";
        for (const char* anchor : {"end", "middle"}) {
            std::vector<std::string> texts;
            for (const Label& label : numbers_anchored(view, anchor)) if (label.text != "0") texts.push_back(label.text);
            std::string all;
            for (const std::string& t : texts) all += " " + t;
            auto decimals = [](const std::string& t) {
                const std::string mantissa = t.substr(0, t.find('e'));
                const std::size_t point = mantissa.find('.');
                return point == std::string::npos ? 0 : int(mantissa.size() - point - 1);
            };
            for (const std::string& t : texts) {
                const bool exponent = t.find('e') != std::string::npos;
                EXPECT_EQ(exponent, texts[0].find('e') != std::string::npos) << name << ", panel \"" << view.title() << "\": ticks" << all;
                if (exponent || !log || std::string(anchor) == "middle") {
                    EXPECT_EQ(decimals(t), decimals(texts[0])) << name << ", panel \"" << view.title() << "\": ticks" << all;
                } else {
                    std::string digits;
                    for (char c : t) if (c >= '1' && c <= '9') digits += c;
                    EXPECT_EQ(digits, "1") << name << ", panel \"" << view.title() << "\": a log axis' tick " << t;
                }
            }
        }
    }
}

TEST(Pictures, EveryAxisWritesItsTicksOneWay) {
    expect_one_format_per_axis(ppo::svg_dashboard(small_numbers_run(), -200, true, 0.0, "PPO on Pendulum-v1, seed 1"), "the dashboard of small numbers");
    expect_one_format_per_axis(ppo::svg_dashboard(negative_run(), -200, true, 0.0, "PPO on Pendulum-v1, seed 1"), "the dashboard");
    expect_one_format_per_axis(ppo::svg_plot(negative_run(), -200, "PPO on Pendulum-v1, seed 1"), "the curve");
    for (const auto& [name, clips] : dashboard_figures) expect_one_format_per_axis(figure(name), name);
    // And the format keeps the values: the small run's learning-rate ticks read 9.00e-4 to 1.05e-3.
    const std::vector<Viewport> views = read_svg(ppo::svg_dashboard(small_numbers_run(), -200, true, 0.0, "t"));
    const Viewport* rates = panel_titled(views, "learning rate");
    ASSERT_NE(rates, nullptr);
    std::string ticks;
    for (const Label& label : numbers_anchored(*rates, "end")) ticks += (ticks.empty() ? "" : ", ") + label.text;
    EXPECT_EQ(ticks, "1.05e-3, 1.00e-3, 9.50e-4, 9.00e-4");
}

// "before clipping" only where the run clips the gradient (max_grad_norm > 0): Pendulum's does not.
TEST(Pictures, TheGradientNormPanelSaysBeforeClippingOnlyWhereItIsClipped) {
    for (double max_grad_norm : {0.0, 0.5}) {
        const std::vector<Viewport> views = read_svg(ppo::svg_dashboard(negative_run(), -200, true, max_grad_norm, "t"));
        const Viewport* norm = panel_titled(views, "grad_norm");
        ASSERT_NE(norm, nullptr);
        EXPECT_EQ(norm->title(), max_grad_norm > 0 ? "grad_norm (before clipping)" : "grad_norm (no clipping)") << max_grad_norm;
    }
    for (const auto& [name, clips] : dashboard_figures) {
        const std::vector<Viewport> views = read_svg(figure(name));
        const Viewport* norm = panel_titled(views, "grad_norm");
        ASSERT_NE(norm, nullptr) << name;
        EXPECT_EQ(norm->title(), clips ? "grad_norm (before clipping)" : "grad_norm (no clipping)") << name;
    }
}

}  // namespace labels

// ---- one sample's graph (--graph, tools/ppo_tools.hpp 2.2): the picture is the tape -------------------------
// draw_sample_graph's SVG is read back box by box (<g class='KIND' data-first data-span data-op
// data-value data-grad>) and compared with the same sample built here independently, on a copy of
// the model: sample_loss with the layers on the tape, backward seeded with 1. Every drawn value and
// gradient must be the tape's, bit for bit; the boxes must cover the sample's nodes once each; each
// box must name the op its record says; the inputs must be labelled; a box without gradient must be
// grey. The samples are made here (a Categorical and a Gaussian model, with old log-probabilities
// set so that one ratio is clipped) and taken from training (TrainOptions::watch).
namespace {
namespace graph {

// The value loss clipped: the old value is an input. Its training's ratios leave the clip range.
struct Categorical : TinyCartPole {
    using LearningFaster = TinyCartPole;
};
// The value loss not clipped; log_std is read directly from the parameters.
struct Gaussian : TinyPendulum {
    struct LearningFaster : TinyPendulum {  // so that some ratios leave the clip range
        static constexpr double learning_rate_actor = 1e-2;
        static constexpr int update_epochs = 4;
    };
};
static_assert(Categorical::Policy::discrete && !Gaussian::Policy::discrete);
static_assert(ppo::Defaults::clip_value_loss && !Gaussian::clip_value_loss);

// A tag's attribute (quoted with ', as the picture writes them), its entities made characters.
std::string attribute_of(const std::string& tag, const std::string& name) {
    const std::size_t at = tag.find(" " + name + "='");
    if (at == std::string::npos) return "";
    const std::size_t from = at + name.size() + 3;
    std::string v = tag.substr(from, tag.find('\'', from) - from);
    for (const auto& [entity, c] : std::vector<std::pair<std::string, std::string>>{{"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}})
        for (std::size_t p = v.find(entity); p != std::string::npos; p = v.find(entity, p + 1)) v.replace(p, entity.size(), c);
    return v;
}

std::vector<double> doubles_of(const std::string& list) {
    std::vector<double> out;
    std::istringstream in(list);
    for (std::string word; in >> word;) {
        char* end = nullptr;
        out.push_back(std::strtod(word.c_str(), &end));
        if (*end != '\0') ADD_FAILURE() << "not a number: '" << word << "'";
    }
    return out;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Drawn {
    std::string kind, op, name;  // name: the bold line, if any
    int first = 0, span = 0;
    bool has_numbers = false;
    std::vector<double> value, grad;
    std::string fill, dash;  // the box's rect
    double x = 0, y = 0, width = 0, height = 0;  // and where it is
};

std::vector<Drawn> drawn_boxes(const std::string& svg) {
    std::vector<Drawn> boxes;
    for (std::size_t at = svg.find("<g class='"); at != std::string::npos; at = svg.find("<g class='", at + 1)) {
        const std::string tag = svg.substr(at, svg.find('>', at) - at + 1);
        const std::size_t close = svg.find("</g>", at);
        const std::string inner = svg.substr(at, close - at);
        Drawn b;
        b.kind = attribute_of(tag, "class");
        b.op = attribute_of(tag, "data-op");
        b.first = std::atoi(attribute_of(tag, "data-first").c_str());
        b.span = std::atoi(attribute_of(tag, "data-span").c_str());
        b.has_numbers = tag.find(" data-value='") != std::string::npos;
        b.value = doubles_of(attribute_of(tag, "data-value"));
        b.grad = doubles_of(attribute_of(tag, "data-grad"));
        const std::size_t rect = inner.find("<rect");
        const std::string rect_tag = rect == std::string::npos ? "" : inner.substr(rect, inner.find('>', rect) - rect + 1);
        b.fill = attribute_of(rect_tag, "fill");
        b.dash = attribute_of(rect_tag, "stroke-dasharray");
        b.x = std::atof(attribute_of(rect_tag, "x").c_str());
        b.y = std::atof(attribute_of(rect_tag, "y").c_str());
        b.width = std::atof(attribute_of(rect_tag, "width").c_str());
        b.height = std::atof(attribute_of(rect_tag, "height").c_str());
        const std::string bold = "<tspan font-weight='bold'>";
        const std::size_t name = inner.find(bold);
        if (name != std::string::npos) {
            const std::size_t from = name + bold.size();
            b.name = attribute_of(" n='" + inner.substr(from, inner.find("</tspan>", from) - from) + "'", "n");
        }
        boxes.push_back(b);
    }
    return boxes;
}

// What each op is called in the picture (written out here, not taken from graph_picture).
std::string op_text(ppo::Op op) {
    using ppo::Op;
    switch (op) {
        case Op::Leaf: return "leaf";
        case Op::Constant: return "constant";
        case Op::Add: return "a + b";
        case Op::Sub: return "a - b";
        case Op::Mul: return "a * b";
        case Op::Div: return "a / b";
        case Op::Neg: return "neg";
        case Op::Exp: return "exp";
        case Op::Log: return "log";
        case Op::Tanh: return "tanh";
        case Op::Relu: return "relu";
        case Op::Square: return "square";
        case Op::Max: return "max";
        case Op::Min: return "min";
        case Op::Clamp: return "clamp";
        case Op::Dot: return "dot";
        case Op::LogSumExp: return "logsumexp";
        case Op::Layer: return "layer";
    }
    return "?";
}

const Drawn* box_named(const std::vector<Drawn>& boxes, const std::string& name) {
    const Drawn* found = nullptr;
    for (const Drawn& b : boxes)
        if (b.name == name) {
            EXPECT_EQ(found, nullptr) << "two boxes named " << name;
            found = &b;
        }
    return found;
}

// A minibatch made here: every array of it, rows 0..n-1 in order.
struct Samples {
    int n = 0;
    std::vector<int> indices;
    std::vector<double> observations, actions, old_log_probs, advantages, returns, old_values;
    ppo::Minibatch batch() const {
        return {n, indices.data(), observations.data(), actions.data(), old_log_probs.data(), advantages.data(), returns.data(),
                old_values.data()};
    }
};

// Four samples of the model's current policy whose old log-probabilities are off by `shifts`:
// sample 0's ratio is e^2 with a positive advantage (the policy loss takes the clipped term),
// sample 1's e^-0.05 (inside the clip range), sample 2's e^-2 with a positive advantage and
// sample 3's e^2 with a negative one (outside the range, but the unclipped term is taken).
template <class Config>
Samples four_samples(const ppo_test::Agent<Config>& agent) {
    using Model = typename ppo_test::Agent<Config>::Model;
    Samples s;
    s.n = 4;
    const double shifts[4] = {-2.0, 0.05, 2.0, -2.0};
    s.advantages = {1.5, -0.5, 0.8, -1.2};  // mean 0.15: normalized, samples 0 and 2 positive, 3 negative
    s.returns = {0.5, -0.3, 1.0, 0.2};
    for (int k = 0; k < s.n; ++k) {
        s.indices.push_back(k);
        double obs[Model::obs_dim], out[Config::Policy::actor_outputs];
        for (int i = 0; i < Model::obs_dim; ++i) obs[i] = 0.1 * (k + 1) * (i % 2 ? -1.0 : 1.0) + 0.03 * i;
        s.observations.insert(s.observations.end(), obs, obs + Model::obs_dim);
        double action[Model::action_size];
        for (int j = 0; j < Model::action_size; ++j) action[j] = Config::Policy::discrete ? double(k % 2) : 0.3 * k - 0.5 + 0.1 * j;
        s.actions.insert(s.actions.end(), action, action + Model::action_size);
        agent.model.actor_outputs(obs, out);
        s.old_log_probs.push_back(Config::Policy::log_prob(out, agent.model.own_params(), action) + shifts[k]);
        s.old_values.push_back(agent.model.value(obs) + (k == 0 ? 0.5 : k == 1 ? -0.5 : 0.01));
    }
    return s;
}

template <class Config>
ppo::LossSettings settings_of() {
    ppo::LossSettings settings;
    settings.clip_range = Config::clip_range;
    settings.value_coef = Config::value_coef;
    settings.entropy_coef = Config::entropy_coef;
    settings.clip_value_loss = Config::clip_value_loss;
    settings.normalize_advantages = Config::normalize_advantages;
    settings.advantage_std_unbiased = Config::advantage_std_unbiased;
    return settings;
}

template <class Config>
ppo::GraphFacts facts_of(ppo_test::Agent<Config>& agent) {
    const ppo::Options options;
    return ppo::graph_request(options, agent).facts;
}

// The same sample on a copy of the model, built here: what every box must show.
template <class Model>
struct Twin {
    std::unique_ptr<Model> model;
    ppo::SampleLoss s;
    int mark = 0, end = 0;
    Twin(const Model& original, const ppo::Minibatch& batch, const ppo::LossSettings& settings, int k)
        : model(std::make_unique<Model>(original)) {
        ppo::Tape& tape = model->tape;
        tape.rewind();
        s = ppo::sample_loss_naive(*model, batch, k, settings, ppo::advantage_scale(batch, settings));
        tape.backward(s.loss, 1.0);
        mark = tape.mark();
        end = tape.size();
    }
    const ppo::Tape& tape() const { return model->tape; }
};

// Draws sample k on `model` and checks every box's value and gradient against the twin, bit for bit.
template <class Model>
void expect_values_and_gradients_are_the_tapes(Model& model, const ppo::Minibatch& batch, const ppo::LossSettings& settings, int k,
                                               const ppo::GraphFacts& facts) {
    const Twin<Model> twin(model, batch, settings, k);
    const std::vector<Drawn> boxes = drawn_boxes(ppo::draw_sample_graph(model, batch, settings, k, false, facts));
    ASSERT_GT(boxes.size(), 10u);
    int checked = 0;
    for (const Drawn& b : boxes) {
        if (b.span == 0) continue;  // a parameter, the categorical action: no node of the sample
        SCOPED_TRACE("box " + b.kind + " '" + b.name + "' (" + b.op + ") at " + std::to_string(b.first));
        ASSERT_TRUE(b.first >= twin.mark && b.first + b.span <= twin.end);
        ASSERT_EQ(b.value.size(), std::size_t(b.span));
        ASSERT_EQ(b.grad.size(), std::size_t(b.span));
        for (int j = 0; j < b.span; ++j) {
            EXPECT_TRUE(same_bits(b.value[std::size_t(j)], twin.tape().values()[b.first + j]))
                << "node " << b.first + j << ": drawn value " << b.value[std::size_t(j)] << ", the tape's " << twin.tape().values()[b.first + j];
            EXPECT_TRUE(same_bits(b.grad[std::size_t(j)], twin.tape().grads()[b.first + j]))
                << "node " << b.first + j << ": drawn gradient " << b.grad[std::size_t(j)] << ", the tape's " << twin.tape().grads()[b.first + j];
            ++checked;
        }
        // Grey exactly when no gradient reaches the box.
        const bool none = std::all_of(b.grad.begin(), b.grad.end(), [](double g) { return g == 0.0; });
        EXPECT_EQ(b.fill == "#f0f0f0" && !b.dash.empty(), none) << "fill " << b.fill << ", dash '" << b.dash << "'";
    }
    EXPECT_EQ(checked, twin.end - twin.mark) << "every node's value and gradient";
    // The loss is the last node, and its gradient the seed.
    EXPECT_EQ(twin.s.loss.index, twin.end - 1);
    EXPECT_EQ(twin.tape().grads()[twin.s.loss.index], 1.0);
}

// Trains Config for `updates` updates and calls `check(agent, place)` before each minibatch from
// minibatch `number` on (a later epoch's: its ratios are not all 1), on the agent training uses,
// until it returns true.
template <class Config, class Check>
void at_training_minibatch(long long number, const Check& check, int updates = 1) {
    auto agent = std::make_unique<ppo_test::Agent<Config>>(7);
    auto trainer = std::make_unique<ppo_test::Trainer<Config>>(*agent, 7);
    struct Context {
        ppo_test::Agent<Config>* agent;
        long long number;
        const Check* check;
        bool done = false;
    } context{agent.get(), number, &check};
    ppo::TrainOptions options;
    options.seed = 7;
    options.total_steps = ppo_test::Agent<Config>::batch_size * updates;
    options.early_stop = false;
    options.quiet = true;
    options.watch = [](const ppo::TrainingMoment& now, void* c) {
        Context& x = *static_cast<Context*>(c);
        if (!now.minibatch || now.minibatch->number < x.number || x.done) return;
        x.done = (*x.check)(*x.agent, *now.minibatch);
    };
    options.watch_context = &context;
    trainer->train(options);
    EXPECT_TRUE(context.done) << "training ended before the check was done, from minibatch " << number;
}

template <class Config>
void expect_values_and_gradients_of_both_kinds_of_sample() {
    ppo_test::Agent<Config> agent(3);
    const Samples samples = four_samples(agent);
    const ppo::GraphFacts facts = facts_of(agent);
    for (int k = 0; k < samples.n; ++k) {
        SCOPED_TRACE("made sample " + std::to_string(k));
        expect_values_and_gradients_are_the_tapes(agent.model, samples.batch(), settings_of<Config>(), k, facts);
    }
    at_training_minibatch<Config>(Config::num_minibatches + 2, [](ppo_test::Agent<Config>& trained, const ppo::MinibatchPlace& place) {
        const ppo::GraphFacts f = facts_of(trained);
        for (int k : {0, 5, place.batch.size - 1}) {
            SCOPED_TRACE("training's sample " + std::to_string(k));
            expect_values_and_gradients_are_the_tapes(trained.model, place.batch, place.settings, k, f);
        }
        return true;
    });
}

TEST(Pictures, GraphValuesAndGradientsAreTheTapesCategorical) { expect_values_and_gradients_of_both_kinds_of_sample<Categorical>(); }
TEST(Pictures, GraphValuesAndGradientsAreTheTapesGaussian) { expect_values_and_gradients_of_both_kinds_of_sample<Gaussian>(); }

// The tape boxes (span > 0) cover [mark, end) once each, in order: no node left out, none twice;
// their spans add up to the sample's nodes, the count the picture prints. The boxes of span 0 are
// no node of the sample: a parameter read directly (before the mark), the categorical action.
template <class Config>
void expect_boxes_tile_the_sample(ppo_test::Agent<Config>& agent, const ppo::Minibatch& batch, const ppo::LossSettings& settings, int k) {
    using Model = typename ppo_test::Agent<Config>::Model;
    const Twin<Model> twin(agent.model, batch, settings, k);
    const std::string svg = ppo::draw_sample_graph(agent.model, batch, settings, k, false, facts_of(agent));
    std::vector<Drawn> boxes = drawn_boxes(svg);
    std::vector<Drawn> tape_boxes;
    int parameters = 0, actions = 0;
    for (const Drawn& b : boxes) {
        if (b.span > 0) { tape_boxes.push_back(b); continue; }
        EXPECT_EQ(b.span, 0) << b.kind;
        EXPECT_FALSE(b.has_numbers) << b.kind << " " << b.name << ": a box of no node has no node's numbers";
        if (b.kind == "parameter") {
            ++parameters;
            EXPECT_TRUE(b.first >= Model::own_offset && b.first < Model::own_offset + Config::Policy::num_own_params) << b.first;
            EXPECT_EQ(b.name, "log_std[" + std::to_string(b.first - Model::own_offset) + "]");
        } else {
            ++actions;
            EXPECT_EQ(b.kind, "action");
            EXPECT_EQ(b.first, -1);
        }
    }
    EXPECT_EQ(parameters, Config::Policy::num_own_params) << "a Gaussian's log_std, each once";
    EXPECT_EQ(actions, Config::Policy::discrete ? 1 : 0) << "a categorical action is no node";
    std::sort(tape_boxes.begin(), tape_boxes.end(), [](const Drawn& a, const Drawn& b) { return a.first < b.first; });
    ASSERT_FALSE(tape_boxes.empty());
    int next = twin.mark, sum = 0;
    for (const Drawn& b : tape_boxes) {
        EXPECT_EQ(b.first, next) << (b.first > next ? "a gap: nodes " + std::to_string(next) + " to " + std::to_string(b.first - 1) + " are drawn nowhere"
                                                     : "node " + std::to_string(b.first) + " is drawn twice");
        next = b.first + b.span;
        sum += b.span;
    }
    EXPECT_EQ(next, twin.end) << "the boxes end where the sample does";
    EXPECT_EQ(sum, twin.end - twin.mark) << "the spans add up to the sample's nodes";
    const std::string printed = std::to_string(twin.end - twin.mark) + " nodes on the tape";
    EXPECT_NE(svg.find(printed), std::string::npos) << "the picture says how many: " << printed;
    // A layer box covers all its outputs; a box of one node otherwise, but the inputs' leaves.
    for (const Drawn& b : tape_boxes) {
        const ppo::Node& last = twin.tape().record(b.first + b.span - 1);
        if (b.kind == "layer") EXPECT_EQ(b.span, last.span) << b.name;
        else if (b.name == "observation") EXPECT_EQ(b.span, Model::obs_dim);
        else if (b.name == "action") EXPECT_EQ(b.span, Model::action_size);
        else EXPECT_EQ(b.span, 1) << b.name << " (" << b.op << ")";
    }
}

TEST(Pictures, GraphBoxesCoverTheSamplesNodesOnceEach) {
    {
        SCOPED_TRACE("Categorical");
        ppo_test::Agent<Categorical> agent(3);
        const Samples samples = four_samples(agent);
        for (int k = 0; k < samples.n; ++k) expect_boxes_tile_the_sample(agent, samples.batch(), settings_of<Categorical>(), k);
    }
    {
        SCOPED_TRACE("Gaussian");
        ppo_test::Agent<Gaussian> agent(3);
        const Samples samples = four_samples(agent);
        for (int k = 0; k < samples.n; ++k) expect_boxes_tile_the_sample(agent, samples.batch(), settings_of<Gaussian>(), k);
    }
}

// Each box says the op its record says: a node's op by name, a layer's shape and activation (its
// last node's record is Op::Layer, the others leaves it covers), the inputs' leaves constants.
template <class Config>
void expect_ops_are_the_records() {
    using Model = typename ppo_test::Agent<Config>::Model;
    ppo_test::Agent<Config> agent(3);
    const Samples samples = four_samples(agent);
    const ppo::LossSettings settings = settings_of<Config>();
    const int k = 0;
    const Twin<Model> twin(agent.model, samples.batch(), settings, k);
    const std::vector<Drawn> boxes = drawn_boxes(ppo::draw_sample_graph(agent.model, samples.batch(), settings, k, false, facts_of(agent)));
    std::vector<std::string> ops_seen;
    int layers = 0;
    for (const Drawn& b : boxes) {
        SCOPED_TRACE("box " + b.kind + " '" + b.name + "' at " + std::to_string(b.first));
        if (b.span == 0) {
            EXPECT_EQ(b.op, b.kind == "action" ? "input, picks" : "parameter");
            continue;
        }
        const ppo::Tape& tape = twin.tape();
        const ppo::Node& last = tape.record(b.first + b.span - 1);
        if (b.kind == "layer") {
            ++layers;
            EXPECT_EQ(int(last.op), int(ppo::Op::Layer));
            for (int j = b.first; j + 1 < b.first + b.span; ++j) EXPECT_EQ(int(tape.record(j).op), int(ppo::Op::Leaf)) << "node " << j;
            EXPECT_EQ(b.op, "layer " + std::to_string(last.count) + " -> " + std::to_string(last.span) + ", " + ppo::activation_name(last.activation));
        } else if (b.name == "observation" || b.name == "action") {
            EXPECT_EQ(b.kind, "input");
            EXPECT_EQ(b.op, "input");
            for (int j = b.first; j < b.first + b.span; ++j) EXPECT_EQ(int(tape.record(j).op), int(ppo::Op::Constant)) << "node " << j;
        } else {
            EXPECT_EQ(b.op, op_text(last.op)) << "the record's op is " << op_text(last.op);
            EXPECT_EQ(b.kind, last.op == ppo::Op::Constant ? "input" : "node");
            ops_seen.push_back(b.op);
        }
    }
    EXPECT_EQ(layers, Model::Actor::num_layers + Model::Critic::num_layers);
    // The loss's own ops are all there (the policy's differ: logsumexp and dot, or exp and square).
    for (const char* op : {"a - b", "exp", "neg", "a * b", "clamp", "max", "square", "a + b", "constant"})
        EXPECT_NE(std::find(ops_seen.begin(), ops_seen.end(), op), ops_seen.end()) << op;
    for (const char* op : Config::Policy::discrete ? std::vector<const char*>{"logsumexp", "dot"} : std::vector<const char*>{"a / b", "exp", "square"})
        EXPECT_NE(std::find(ops_seen.begin(), ops_seen.end(), op), ops_seen.end()) << op;
}

TEST(Pictures, GraphOpsAreTheRecordsOpsCategorical) { expect_ops_are_the_records<Categorical>(); }
TEST(Pictures, GraphOpsAreTheRecordsOpsGaussian) { expect_ops_are_the_records<Gaussian>(); }

// Each made-up sample (four_samples: 0 is clipped) drawn, beside its twin: check(samples, k, twin, svg).
template <class Config, class Check>
void for_each_drawn_sample(const Check& check) {
    using Model = typename ppo_test::Agent<Config>::Model;
    ppo_test::Agent<Config> agent(3);
    const Samples samples = four_samples(agent);
    const ppo::Minibatch batch = samples.batch();
    const ppo::LossSettings settings = settings_of<Config>();
    for (int k = 0; k < samples.n; ++k) {
        SCOPED_TRACE("sample " + std::to_string(k));
        const Twin<Model> twin(agent.model, batch, settings, k);
        check(samples, k, twin, ppo::draw_sample_graph(agent.model, batch, settings, k, false, facts_of(agent)));
    }
}

// The inputs are named, and each name is on its node, with the minibatch's number: the observation,
// the action (a Gaussian's ActionDim leaves; a categorical one the index that picks the
// log-probability), the old log-probability, the advantage normalized over the minibatch, the
// return, and with the clipped value loss the old value.
template <class Config>
void expect_inputs_are_labelled() {
    using Model = typename ppo_test::Agent<Config>::Model;
    for_each_drawn_sample<Config>([](const Samples& samples, int k, const Twin<Model>& twin, const std::string& svg) {
        const ppo::Minibatch batch = samples.batch();
        const ppo::LossSettings settings = settings_of<Config>();
        const std::vector<Drawn> boxes = drawn_boxes(svg);
        auto expect_input = [&](const std::string& name, int first, std::vector<double> values) {
            const Drawn* b = box_named(boxes, name);
            ASSERT_NE(b, nullptr) << "no box named '" << name << "'";
            EXPECT_EQ(b->kind, "input") << name;
            EXPECT_EQ(b->first, first) << name;
            ASSERT_EQ(b->value.size(), values.size()) << name;
            for (std::size_t j = 0; j < values.size(); ++j) EXPECT_TRUE(same_bits(b->value[j], values[j])) << name << " " << j << ": " << b->value[j] << " vs " << values[j];
        };
        const double* obs = &samples.observations[std::size_t(k * Model::obs_dim)];
        expect_input("observation", twin.s.first_observation, std::vector<double>(obs, obs + Model::obs_dim));
        if constexpr (Config::Policy::discrete) {
            const Drawn* action = box_named(boxes, "action");
            ASSERT_NE(action, nullptr);
            EXPECT_EQ(action->kind, "action");
            EXPECT_EQ(action->span, 0);
            const std::string picked = "log-prob of action " + std::to_string(k % 2);
            const Drawn* log_prob = box_named(boxes, picked);
            ASSERT_NE(log_prob, nullptr) << picked;
            EXPECT_EQ(log_prob->first, twin.s.policy.log_prob.index);
        } else {
            const double* a = &samples.actions[std::size_t(k * Model::action_size)];
            expect_input("action", twin.s.policy.first_action, std::vector<double>(a, a + Model::action_size));
            const Drawn* log_prob = box_named(boxes, "log-prob of the action");
            ASSERT_NE(log_prob, nullptr);
            EXPECT_EQ(log_prob->first, twin.s.policy.log_prob.index);
        }
        expect_input("old log-prob", twin.s.old_log_prob.index, {samples.old_log_probs[std::size_t(k)]});
        const ppo::AdvantageScale scale = ppo::advantage_scale(batch, settings);
        EXPECT_NE(scale.std, 1.0) << "normalized";
        expect_input("advantage (normalized)", twin.s.advantage.index, {(samples.advantages[std::size_t(k)] - scale.mean) / scale.std});
        expect_input("return", twin.s.returns.index, {samples.returns[std::size_t(k)]});
        if (Config::clip_value_loss) expect_input("old value", twin.s.old_value.index, {samples.old_values[std::size_t(k)]});
        else EXPECT_EQ(box_named(boxes, "old value"), nullptr) << "no old value without the clipped value loss";
        // The formulas' other nodes are named on theirs.
        const std::vector<std::pair<std::string, int>> named{
            {"entropy", twin.s.policy.entropy.index}, {"log-ratio", twin.s.log_ratio.index}, {"ratio", twin.s.ratio.index},
            {"unclipped: -A r", twin.s.unclipped.index}, {"clipped: -A clamp(r)", twin.s.clipped.index}, {"policy loss", twin.s.pg_loss.index},
            {"value loss", twin.s.v_loss.index}, {"loss", twin.s.loss.index}};
        for (const auto& [name, index] : named) {
            const Drawn* b = box_named(boxes, name);
            ASSERT_NE(b, nullptr) << name;
            EXPECT_EQ(b->first, index) << name;
            EXPECT_EQ(b->kind, "node") << name;
        }
        // The networks' outputs: the actor's last layer gives the logits or the mean, the critic's V(s).
        bool actor_out = false, critic_out = false;
        for (const Drawn& b : boxes) {
            if (b.kind != "layer") continue;
            if (b.first == twin.s.actor_out) actor_out = b.name == "actor layer " + std::to_string(Model::Actor::num_layers) + (Config::Policy::discrete ? ": logits" : ": mean");
            if (b.first == twin.s.critic_out) critic_out = b.name == "critic layer " + std::to_string(Model::Critic::num_layers) + ": value V(s)";
        }
        EXPECT_TRUE(actor_out) << "the actor's output layer is named";
        EXPECT_TRUE(critic_out) << "the critic's output layer is named";
    });
}

TEST(Pictures, GraphNamesItsInputsCategorical) { expect_inputs_are_labelled<Categorical>(); }
TEST(Pictures, GraphNamesItsInputsGaussian) { expect_inputs_are_labelled<Gaussian>(); }

// A minibatch picks rollout rows (Minibatch::indices): sample k's action is row indices[k]'s, and
// so is the name of the log-probability it picks. With rows shuffled, sample k's row is not k.
TEST(Pictures, GraphNamesTheActionOfTheSamplesOwnRow) {
    ppo_test::Agent<Categorical> agent(3);
    Samples samples = four_samples(agent);
    samples.indices = {1, 0, 3, 2};  // row r's action is r % 2: each sample's row has the other action
    const ppo::Minibatch batch = samples.batch();
    for (int k = 0; k < samples.n; ++k) {
        SCOPED_TRACE("sample " + std::to_string(k));
        const std::vector<Drawn> boxes =
            drawn_boxes(ppo::draw_sample_graph(agent.model, batch, settings_of<Categorical>(), k, false, facts_of(agent)));
        const int action = int(samples.actions[std::size_t(samples.indices[std::size_t(k)])]);
        EXPECT_NE(box_named(boxes, "log-prob of action " + std::to_string(action)), nullptr);
        EXPECT_EQ(box_named(boxes, "log-prob of action " + std::to_string(1 - action)), nullptr);
    }
}

// A sample whose policy loss took the clipped term: no gradient reaches the ratio (nor the
// unclipped term, max's losing branch), and their boxes are grey; with clipped_only it is drawn
// the same, and the other samples (a ratio inside the range, or outside it with the unclipped
// term taken) are not drawn at all. Also a clipped sample that training found (--graph-sample
// clipped): the first of a later minibatch whose policy loss took the clipped term.
template <class Config>
void expect_a_clipped_ratio_has_no_gradient(ppo_test::Agent<Config>& agent, const ppo::Minibatch& batch, const ppo::LossSettings& settings, int k) {
    using Model = typename ppo_test::Agent<Config>::Model;
    const Twin<Model> twin(agent.model, batch, settings, k);
    ASSERT_GT(twin.s.clipped.value(), twin.s.unclipped.value()) << "sample " << k << " is not clipped";
    const std::string svg = ppo::draw_sample_graph(agent.model, batch, settings, k, false, facts_of(agent));
    EXPECT_TRUE(ppo::draw_sample_graph(agent.model, batch, settings, k, true, facts_of(agent)) == svg) << "clipped_only draws it otherwise";
    const std::vector<Drawn> boxes = drawn_boxes(svg);
    for (const char* name : {"ratio", "unclipped: -A r", "log-ratio"}) {
        const Drawn* b = box_named(boxes, name);
        ASSERT_NE(b, nullptr) << name;
        ASSERT_EQ(b->grad.size(), 1u) << name;
        EXPECT_EQ(b->grad[0], 0.0) << name << ": its gradient";
        EXPECT_EQ(b->fill, "#f0f0f0") << name << " is not grey";
        EXPECT_EQ(b->dash, "3 2") << name << " is not dashed";
    }
    for (const char* name : {"clipped: -A clamp(r)", "policy loss", "loss"}) {
        const Drawn* b = box_named(boxes, name);
        ASSERT_NE(b, nullptr) << name;
        EXPECT_NE(b->grad.at(0), 0.0) << name;
        EXPECT_NE(b->fill, "#f0f0f0") << name << " is grey, but a gradient reaches it";
    }
    EXPECT_NE(svg.find("clipped. The policy loss took -A clamp(r)"), std::string::npos);
}

template <class Config>
void expect_clipped_samples_drawn_and_others_not() {
    using Model = typename ppo_test::Agent<Config>::Model;
    ppo_test::Agent<Config> agent(3);
    const Samples samples = four_samples(agent);
    const ppo::Minibatch batch = samples.batch();
    const ppo::LossSettings settings = settings_of<Config>();
    expect_a_clipped_ratio_has_no_gradient(agent, batch, settings, 0);
    for (int k = 1; k < samples.n; ++k) {
        SCOPED_TRACE("sample " + std::to_string(k));
        const Twin<Model> twin(agent.model, batch, settings, k);
        EXPECT_LE(twin.s.clipped.value(), twin.s.unclipped.value()) << "not clipped";
        EXPECT_TRUE(ppo::draw_sample_graph(agent.model, batch, settings, k, true, facts_of(agent)).empty()) << "clipped_only drew it";
        const std::vector<Drawn> boxes = drawn_boxes(ppo::draw_sample_graph(agent.model, batch, settings, k, false, facts_of(agent)));
        const Drawn* ratio = box_named(boxes, "ratio");
        ASSERT_NE(ratio, nullptr);
        EXPECT_NE(ratio->grad.at(0), 0.0) << "the gradient reaches the ratio";
        EXPECT_NE(ratio->fill, "#f0f0f0");
        EXPECT_EQ(ratio->dash, "");
    }
    // In training: the first sample from the second epoch on whose policy loss took the clipped
    // term, as --graph-sample clipped finds it (the Gaussian's ratios move less: it learns faster).
    using Training = typename Config::LearningFaster;
    at_training_minibatch<Training>(Training::num_minibatches + 1, [](ppo_test::Agent<Training>& trained, const ppo::MinibatchPlace& place) {
        using Model = typename ppo_test::Agent<Training>::Model;
        for (int k = 0; k < place.batch.size; ++k) {
            const std::string drawn = ppo::draw_sample_graph(trained.model, place.batch, place.settings, k, true, facts_of(trained));
            const Twin<Model> twin(trained.model, place.batch, place.settings, k);
            EXPECT_EQ(drawn.empty(), !(twin.s.clipped.value() > twin.s.unclipped.value())) << "sample " << k;
            if (drawn.empty()) continue;
            expect_a_clipped_ratio_has_no_gradient(trained, place.batch, place.settings, k);
            return true;
        }
        return false;
    }, 8);
}

TEST(Pictures, GraphOfAClippedSampleHasNoGradientAtTheRatioCategorical) { expect_clipped_samples_drawn_and_others_not<Categorical>(); }
TEST(Pictures, GraphOfAClippedSampleHasNoGradientAtTheRatioGaussian) { expect_clipped_samples_drawn_and_others_not<Gaussian>(); }

// Drawing changes nothing: the model's gradients (here a minibatch's, as training leaves them before
// its step), its parameters and the tape's size are as they were, drawn or not (clipped_only), and
// the next minibatch's loss and gradients are those of a model that drew nothing.
template <class Config>
void expect_drawing_leaves_the_model_as_it_was() {
    using Model = typename ppo_test::Agent<Config>::Model;
    ppo_test::Agent<Config> agent(3);
    const Samples samples = four_samples(agent);
    const ppo::Minibatch batch = samples.batch();
    ppo::LossSettings settings = settings_of<Config>();
    ppo::loss_and_gradients(agent.model, batch, settings);
    const std::vector<double> grads(agent.model.grads(), agent.model.grads() + Model::num_params);
    const std::vector<double> params = helpers::parameters(agent);
    ASSERT_TRUE(std::any_of(grads.begin(), grads.end(), [](double g) { return g != 0.0; }));
    auto untouched = std::make_unique<Model>(agent.model);
    const int size = agent.model.tape.size();
    EXPECT_EQ(size, agent.model.tape.mark());
    for (int k = 0; k < samples.n; ++k)
        for (bool clipped_only : {false, true}) {
            SCOPED_TRACE("sample " + std::to_string(k) + (clipped_only ? ", clipped only" : ""));
            const std::string svg = ppo::draw_sample_graph(agent.model, batch, settings, k, clipped_only, facts_of(agent));
            EXPECT_EQ(svg.empty(), clipped_only && k != 0);
            EXPECT_EQ(agent.model.tape.size(), size) << "the tape is rewound";
            EXPECT_TRUE(helpers::bit_identical(std::vector<double>(agent.model.grads(), agent.model.grads() + Model::num_params), grads))
                << "the gradients are restored";
            EXPECT_TRUE(helpers::bit_identical(helpers::parameters(agent), params));
        }
    // And the next minibatch (the batched layers, as training computes it) is the same.
    const ppo::LossStats a = ppo::loss_and_gradients(agent.model, batch, settings);
    const ppo::LossStats b = ppo::loss_and_gradients(*untouched, batch, settings);
    EXPECT_TRUE(same_bits(a.loss, b.loss));
    EXPECT_TRUE(helpers::bit_identical(std::vector<double>(agent.model.grads(), agent.model.grads() + Model::num_params),
                                       std::vector<double>(untouched->grads(), untouched->grads() + Model::num_params)));
}

TEST(Pictures, GraphDrawingLeavesTheGradientsAndTheTapeAsTheyWereCategorical) { expect_drawing_leaves_the_model_as_it_was<Categorical>(); }
TEST(Pictures, GraphDrawingLeavesTheGradientsAndTheTapeAsTheyWereGaussian) { expect_drawing_leaves_the_model_as_it_was<Gaussian>(); }


// ---- the graph as a learner reads it (issue 30): arrows, a legend, the value loss's branches named ----

// An edge: a <path> of the picture (not of a marker's drawing, in <defs>), from its start to its end.
struct Edge {
    double x1 = 0, y1 = 0, x2 = 0, y2 = 0;
    std::string stroke, dash, marker_start, marker_end;
};

std::vector<Edge> drawn_edges(const std::string& svg) {
    std::vector<Edge> edges;
    const std::size_t defs_end = svg.find("</defs>");
    for (std::size_t at = svg.find("<path "); at != std::string::npos; at = svg.find("<path ", at + 1)) {
        if (defs_end != std::string::npos && at < defs_end) continue;
        const std::string tag = svg.substr(at, svg.find('>', at) - at + 1);
        if (svg.rfind("<g id='legend'", at) != std::string::npos && svg.rfind("<g id='legend'", at) > svg.rfind("</g>", at)) continue;
        Edge e;
        double c[4];
        EXPECT_EQ(std::sscanf(attribute_of(tag, "d").c_str(), "M%lf,%lf C%lf,%lf %lf,%lf %lf,%lf", &e.x1, &e.y1, &c[0], &c[1], &c[2], &c[3], &e.x2,
                              &e.y2), 8) << tag;
        e.stroke = attribute_of(tag, "stroke");
        e.dash = attribute_of(tag, "stroke-dasharray");
        e.marker_start = attribute_of(tag, "marker-start");
        e.marker_end = attribute_of(tag, "marker-end");
        edges.push_back(e);
    }
    return edges;
}

// The box whose rect's top (or bottom) edge holds the point, if any.
const Drawn* box_at(const std::vector<Drawn>& boxes, double x, double y, bool top) {
    for (const Drawn& b : boxes)
        if (x >= b.x - 0.06 && x <= b.x + b.width + 0.06 && std::abs(y - (top ? b.y : b.y + b.height)) < 0.06) return &b;
    return nullptr;
}

// Every edge is an arrow: an arrowhead (a marker, turned along the path) at its end, which is the
// top of the box that reads the value; it starts at the bottom of the box that made it, higher up.
// So every arrow points from input to consumer, toward the loss: none leaves the loss, none
// reaches the observation.
template <class Config>
void expect_edges_are_arrows_toward_the_loss() {
    using Model = typename ppo_test::Agent<Config>::Model;
    for_each_drawn_sample<Config>([](const Samples&, int, const Twin<Model>&, const std::string& svg) {
        const std::vector<Drawn> boxes = drawn_boxes(svg);
        const std::vector<Edge> edges = drawn_edges(svg);
        ASSERT_GT(edges.size(), boxes.size() - 2) << "every box but the inputs is read from another";
        for (const Edge& e : edges) {
            SCOPED_TRACE("the edge from " + std::to_string(e.x1) + "," + std::to_string(e.y1) + " to " + std::to_string(e.x2) + "," + std::to_string(e.y2));
            EXPECT_EQ(e.marker_start, "") << "an arrowhead at the value's source";
            ASSERT_EQ(e.marker_end.rfind("url(#", 0), 0u) << "no arrowhead: marker-end '" << e.marker_end << "'";
            const std::string id = e.marker_end.substr(5, e.marker_end.size() - 6);
            const std::size_t marker = svg.find("<marker id='" + id + "'");
            ASSERT_NE(marker, std::string::npos) << "marker " << id << " is not defined";
            const std::string marker_tag = svg.substr(marker, svg.find('>', marker) - marker + 1);
            EXPECT_EQ(attribute_of(marker_tag, "orient"), "auto") << "the arrowhead turns along its path";
            EXPECT_NE(svg.find("<path", marker), std::string::npos);
            EXPECT_LT(svg.find("<path", marker), svg.find("</marker>", marker)) << "marker " << id << " draws nothing";
            const Drawn* from = box_at(boxes, e.x1, e.y1, false);
            const Drawn* to = box_at(boxes, e.x2, e.y2, true);
            ASSERT_NE(from, nullptr) << "the edge does not start at a box's bottom";
            ASSERT_NE(to, nullptr) << "the edge does not end at a box's top";
            EXPECT_LT(from->y, to->y) << from->name << " -> " << to->name;
            EXPECT_NE(from->name, "loss");
            EXPECT_NE(to->name, "observation");
        }
    });
}

TEST(Pictures, GraphEdgesAreArrowsFromInputToConsumerCategorical) { expect_edges_are_arrows_toward_the_loss<Categorical>(); }
TEST(Pictures, GraphEdgesAreArrowsFromInputToConsumerGaussian) { expect_edges_are_arrows_toward_the_loss<Gaussian>(); }

// The legend (<g id='legend'>): a swatch (a rect, or an edge's path) and the words after it.
struct LegendEntry {
    std::string shape, fill, stroke, dash, text;
    bool operator==(const LegendEntry& o) const { return shape == o.shape && fill == o.fill && stroke == o.stroke && dash == o.dash && text == o.text; }
};

std::vector<LegendEntry> legend_of(const std::string& svg) {
    std::vector<LegendEntry> entries;
    const std::size_t at = svg.find("<g id='legend'");
    if (at == std::string::npos) return entries;
    const std::string legend = svg.substr(at, svg.find("</g>", at) - at);
    for (std::size_t p = legend.find('<', 1); p != std::string::npos; p = legend.find('<', p + 1)) {
        const std::string tag = legend.substr(p, legend.find('>', p) - p + 1);
        if (tag.rfind("<rect", 0) == 0 || tag.rfind("<path", 0) == 0) {
            entries.push_back({tag.substr(1, 4), attribute_of(tag, "fill"), attribute_of(tag, "stroke"), attribute_of(tag, "stroke-dasharray"), ""});
        } else if (tag.rfind("<text", 0) == 0 && !entries.empty() && entries.back().text.empty()) {
            const std::size_t from = p + tag.size();
            entries.back().text = legend.substr(from, legend.find("</text>", from) - from);
        }
    }
    return entries;
}

// Every fill a box has is in the legend, with words, and so are its dashed border and every kind
// of edge. The legend is the same whatever the sample, so it explains every fill a box
// can have, the Gaussian's parameter's too in a categorical picture.
TEST(Pictures, GraphLegendExplainsEveryColourABoxOrAnEdgeHas) {
    std::vector<LegendEntry> legend;
    std::vector<std::string> fills_seen;
    auto check = [&](const Samples&, int, const auto&, const std::string& svg) {
        const std::vector<LegendEntry> entries = legend_of(svg);
        ASSERT_FALSE(entries.empty()) << "no legend";
        if (legend.empty()) legend = entries;
        EXPECT_TRUE(entries == legend) << "the legend differs from one picture to another";
        for (const LegendEntry& e : entries) EXPECT_NE(e.text, "") << e.shape << " " << e.fill << ": no words";
        for (const Drawn& b : drawn_boxes(svg)) {
            bool fill = false, dash = b.dash.empty();  // (the action's: an input's fill, no gradient's dashes)
            for (const LegendEntry& e : entries) {
                fill = fill || (e.shape == "rect" && e.fill == b.fill);
                dash = dash || (e.shape == "rect" && e.dash == b.dash);
            }
            EXPECT_TRUE(fill) << b.kind << " '" << b.name << "': fill " << b.fill << " is not in the legend";
            EXPECT_TRUE(dash) << b.kind << " '" << b.name << "': a border dashed '" << b.dash << "' is not in the legend";
            if (std::find(fills_seen.begin(), fills_seen.end(), b.fill) == fills_seen.end()) fills_seen.push_back(b.fill);
        }
        for (const Edge& edge : drawn_edges(svg)) {
            bool explained = false;
            for (const LegendEntry& e : entries) explained = explained || (e.shape == "path" && e.stroke == edge.stroke && e.dash == edge.dash);
            EXPECT_TRUE(explained) << "an edge of stroke " << edge.stroke << ", dash '" << edge.dash << "' is not in the legend";
        }
    };
    for_each_drawn_sample<Categorical>(check);
    for_each_drawn_sample<Gaussian>(check);
    // The five: an op, a layer, an input or constant, a parameter, and grey.
    EXPECT_EQ(fills_seen.size(), 5u) << "the samples drawn here show every fill";
}

// The value loss's boxes are named as the policy loss's are: each branch of the clipped value
// loss (CleanRL's max of two squared errors) by what it computes, and the one squared error of the
// unclipped. Their values are computed here from the named inputs' (the same operations: the same bits).
template <class Config>
void expect_value_loss_named() {
    using Model = typename ppo_test::Agent<Config>::Model;
    for_each_drawn_sample<Config>([](const Samples&, int, const Twin<Model>& twin, const std::string& svg) {
        const ppo::LossSettings settings = settings_of<Config>();
        const std::vector<Drawn> boxes = drawn_boxes(svg);
        auto expect_box = [&](const std::string& name, const std::string& op, double value) {
            const Drawn* b = box_named(boxes, name);
            ASSERT_NE(b, nullptr) << "no box named '" << name << "'";
            EXPECT_EQ(b->kind, "node") << name;
            EXPECT_EQ(b->op, op) << name;
            ASSERT_EQ(b->value.size(), 1u) << name;
            EXPECT_TRUE(same_bits(b->value[0], value)) << name << ": " << b->value[0] << ", computed " << value;
        };
        const double v = twin.s.value.value(), ret = twin.s.returns.value(), error = v - ret;
        expect_box("value - return", "a - b", error);
        const double* v_loss = nullptr;
        for (const Drawn& b : boxes) if (b.name == "value loss") v_loss = b.value.data();
        ASSERT_NE(v_loss, nullptr);
        if constexpr (Config::clip_value_loss) {
            const double old = twin.s.old_value.value(), clip = settings.clip_range;
            const double clipped_value = std::min(std::max(v - old, -clip), clip) + old, clipped_error = clipped_value - ret;
            expect_box("unclipped: (value - return)^2", "square", error * error);
            expect_box("value - old value", "a - b", v - old);
            expect_box("clipped value", "a + b", clipped_value);
            expect_box("clipped value - return", "a - b", clipped_error);
            expect_box("clipped: (clipped value - return)^2", "square", clipped_error * clipped_error);
            expect_box("larger squared error", "max", std::max(error * error, clipped_error * clipped_error));
            EXPECT_TRUE(same_bits(*v_loss, 0.5 * std::max(error * error, clipped_error * clipped_error)));
        } else {
            expect_box("squared error", "square", error * error);
            for (const char* name : {"unclipped: (value - return)^2", "clipped value", "larger squared error"})
                EXPECT_EQ(box_named(boxes, name), nullptr) << name << ": the value loss is not clipped";
            EXPECT_TRUE(same_bits(*v_loss, 0.5 * (error * error)));
        }
        // No op of the value loss is left unnamed but its clamp (named by its op, as the policy
        // loss's is) and the constants.
        for (const Drawn& b : boxes) {
            const bool of_the_value_loss = b.kind == "node" && b.first > twin.s.returns.index && b.first < twin.s.v_loss.index;
            EXPECT_TRUE(!of_the_value_loss || b.op == "clamp" || !b.name.empty()) << "an unnamed " << b.op << " at node " << b.first;
        }
    });
}

TEST(Pictures, GraphNamesTheValueLossBranchesClipped) { expect_value_loss_named<Categorical>(); }
TEST(Pictures, GraphNamesTheValueLossUnclipped) { expect_value_loss_named<Gaussian>(); }

}  // namespace graph
}  // namespace
