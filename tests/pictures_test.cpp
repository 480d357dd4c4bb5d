// pictures_test.cpp: the pictures of ppo.hpp appendix B. First --replay, which draws the episode it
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
    const std::string svg = ppo::svg_dashboard(run, -200, true, "PPO on Pendulum-v1, seed 1");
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
    ppo::Agent<TinyCartPole> agent(5);
    ppo::PlayedEpisode<ppo::CartPole> recorded;
    ppo::evaluate(agent, 1, 77, false, &recorded);
    const ppo::TrainResult run = negative_run();
    const std::vector<std::pair<std::string, std::string>> pictures{
        {"the curve", ppo::svg_plot(run, -200, title)},
        {"the dashboard", ppo::svg_dashboard(run, -200, true, title)},
        {"the replay", ppo::svg_replay(ppo::replay_frames(recorded), title)}};
    for (const auto& [name, svg] : pictures) {
        EXPECT_NE(svg.find(written), std::string::npos) << name << ": the title is not there whole and escaped";
        EXPECT_EQ(svg.find("<v1>"), std::string::npos) << name << ": a < of the title is left as markup";
        EXPECT_EQ(svg.find("Cart & Pole"), std::string::npos) << name << ": an & of the title is left bare";
        EXPECT_EQ(svg.compare(svg.size() - 7, 7, "</svg>\n"), 0) << name << ": the file does not end as an SVG";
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

}  // namespace labels
