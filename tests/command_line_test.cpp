// command_line_test.cpp: the programs' command line (tools/ppo_tools.hpp section 3), run as a learner runs
// them: ppo_cartpole (and ppo_acrobot) with flags, their exit codes and messages, the result line,
// --save and --load, --csv, --plot, --stats, --dashboard and --replay; and what `make run` and
// `make run-acrobot` do, solve their environments.
#include <gtest/gtest.h>

#include "ppo.hpp"
#include "markdown.hpp"  // shell_quote
#include "test_helpers.hpp"

#include <sys/wait.h>  // WIFEXITED, WEXITSTATUS: std::system's status (POSIX)

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

using helpers::lines_of;
using helpers::read_bytes;
using helpers::read_text;
using helpers::TempDir;
using helpers::TinyCartPole;
using helpers::write_bytes;
using markdown::shell_quote;

struct Outcome {
    int status = -1;  // the exit code
    std::string out, err;
};

class Cli : public TempDir {
protected:
    int runs = 0;
    const char* program = PPO_CARTPOLE_BIN;  // the program run() runs
    // Runs the program with `args`; stdout and stderr go to files (or both to one, `merged`).
    Outcome run(const std::string& args, bool merged = false) {
        const std::string n = std::to_string(runs++);
        const std::string out = path("stdout" + n), err = path("stderr" + n);
        const std::string command = shell_quote(program) + " " + args + " > " + shell_quote(out) +
                                    (merged ? " 2>&1" : " 2> " + shell_quote(err)) + " < /dev/null";
        const int raw = std::system(command.c_str());
        Outcome o;
        EXPECT_TRUE(WIFEXITED(raw)) << command;
        o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
        o.out = read_text(out);
        o.err = merged ? o.out : read_text(err);
        return o;
    }
    // Each command line of `cases` is refused before anything runs: exit 2, its message (and the
    // usage, if `with_usage`), no result line.
    void expect_refused(const std::vector<std::pair<std::string, std::string>>& cases, bool with_usage) {
        for (const auto& [args, message] : cases) {
            SCOPED_TRACE(args);
            const Outcome o = run(args, true);
            EXPECT_EQ(o.status, 2) << o.out;
            EXPECT_NE(o.out.find(message), std::string::npos) << o.out;
            if (with_usage) {
                EXPECT_NE(o.out.find("usage:"), std::string::npos) << o.out;
            }
            EXPECT_EQ(o.out.find("result env="), std::string::npos) << "it must not have run: " << o.out;
        }
    }
};

// "result k1=v1 k2=v2 ..." -> the keys in order, and their values.
std::vector<std::pair<std::string, std::string>> tokens_of(const std::string& line) {
    std::vector<std::pair<std::string, std::string>> kv;
    std::istringstream in(line);
    std::string word;
    in >> word;  // "result"
    while (in >> word) {
        const std::size_t eq = word.find('=');
        kv.emplace_back(word.substr(0, eq), eq == std::string::npos ? "" : word.substr(eq + 1));
    }
    return kv;
}

bool is_timing(const std::string& key) { return key == "train_seconds" || key.find("_us_") != std::string::npos; }

TEST_F(Cli, BadFlagsExitWithStatus2AndSayWhichFlag) {
    const std::vector<std::pair<std::string, std::string>> cases{
        {"--bogus", "--bogus"},
        {"--seed", "--seed"},
        {"--seed abc", "--seed"},
        {"--steps -5", "--steps"},
        {"--eval-episodes 0", "--eval-episodes"},
        {"--steps 12x", "--steps"},
        // A number is its digits alone: no sign, no space before or after.
        {"--graph g.svg --graph-minibatch ' 3'", "--graph-minibatch needs a whole number"},
        {"--graph g.svg --graph-minibatch '+3'", "--graph-minibatch needs a whole number"},
        {"--graph g.svg --graph-minibatch '3 '", "--graph-minibatch needs a whole number"},
        {"--seed ' 7'", "--seed needs a whole number"},
        {"--quiet --load", "--load"},
        // An empty name is refused, not taken for "not given" (--load "$UNSET" must not train).
        {"--load ''", "--load needs a file name"},
        {"--save ''", "--save needs a file name"},
        {"--csv ''", "--csv needs a file name"},
        {"--plot ''", "--plot needs a file name"},
        {"--replay ''", "--replay needs a file name"},
        {"--live-replay ''", "--live-replay needs a file name"},
        {"--replay x.svg --live-replay x.svg", "--replay and --live-replay name the same file"},
        {"--load x.ckpt --live-replay y.svg", "--live-replay does nothing with --load"},
        // Two outputs naming one file would destroy it; so would a file and another's temporary.
        {"--save x.out --csv x.out", "--save and --csv name the same file"},
        {"--save x.out --plot x.out", "--save and --plot name the same file"},
        {"--csv x.out --plot x.out", "--csv and --plot name the same file"},
        {"--plot x.out --replay x.out", "--plot and --replay name the same file"},
        {"--load x.out --replay x.out", "--load and --replay name the same file"},
        {"--load x.out --save y.out --plot x.out", "--plot does nothing with --load"},
        // Flags that would do nothing with --load are refused, not ignored.
        {"--load a.ckpt --steps 100", "--steps does nothing with --load"},
        {"--load a.ckpt --no-early-stop", "--no-early-stop does nothing with --load"},
        {"--load a.ckpt --csv c.csv", "--csv does nothing with --load"},
        {"--load a.ckpt --stats s.csv", "--stats does nothing with --load"},
        {"--csv x.out --stats x.out", "--csv and --stats name the same file"},
        {"--save x.out --export x.out", "--save and --export name the same file"},
        {"--export ''", "--export needs a file name"},
        // An output that is not a regular file, or in no folder, is refused before training.
        {"--csv /dev/null", "--csv: /dev/null exists and is not a regular file"},
        {"--replay /dev/null", "--replay: /dev/null exists and is not a regular file"},
        {"--save /nonexistent_folder/x.ckpt", "--save: the folder /nonexistent_folder does not exist"},
        // A name longer than a folder allows is refused before training, not after it (both renames failed).
        {"--graph " + std::string(300, 'g') + ".svg", "--graph: the name gggggggggggggggggggggggg... is 304 bytes long; this folder allows at most 255"},
        {"--save " + std::string(256, 's'), "--save: the name ssssssssssssssssssssssss... is 256 bytes long"},
        // A repeated flag is refused (which value was meant?), and so are flags that contradict.
        {"--seed 1 --seed 2", "--seed is given twice"},
        {"--quiet --quiet", "--quiet is given twice"},
        {"--render --quiet", "--render draws the episode, --quiet prints only the result line"},
    };
    expect_refused(cases, true);
    // The message goes to stderr, not stdout.
    const Outcome split = run("--bogus");
    EXPECT_EQ(split.status, 2);
    EXPECT_EQ(split.out, "");
    EXPECT_NE(split.err.find("--bogus"), std::string::npos) << split.err;
}

// --set NAME=VALUE: what it refuses, before anything runs, and why (its runs: tests/set_flag_test.sh;
// the values the configuration's checks refuse: CMakeLists.txt's SetRefused tests).
TEST_F(Cli, SetRefusesWhatARebuildWouldNotGive) {
    const std::vector<std::pair<std::string, std::string>> cases{
        {"--set", "--set needs a value"},
        {"--set gamma", "--set needs NAME=VALUE, not 'gamma'"},
        {"--set gama=0.5", "--set: unknown hyperparameter 'gama' (did you mean gamma?)"},
        {"--set learning_rate=1e-3", "--set: unknown hyperparameter 'learning_rate' (did you mean learning_rate_actor?)"},
        {"--set zzz=1", "--set: unknown hyperparameter 'zzz' (--config lists them)"},
        // A size is the trainer's shape, compiled: it says so, and how to change it.
        {"--set num_envs=8", "--set num_envs: num_envs is a size, fixed when the program is compiled"},
        {"--set num_steps=64", "--set num_steps: num_steps is a size"},
        {"--set activation=tanh", "--set activation: activation is a size"},
        // The value is the whole text, of the constant's kind, as C++ would take the constant.
        {"--set update_epochs=2.7", "--set update_epochs=2.7: update_epochs is a whole number, not '2.7'"},
        {"--set update_epochs=+3", "update_epochs is a whole number, not '+3'"},
        {"--set 'update_epochs= 3'", "update_epochs is a whole number, not ' 3'"},
        {"--set 'update_epochs=3 '", "update_epochs is a whole number, not '3 '"},
        {"--set update_epochs=99999999999", "update_epochs must fit an int, not 99999999999"},
        {"--set gamma=", "gamma is a number, not ''"},
        {"--set gamma=0.9x", "gamma is a number, not '0.9x'"},
        {"--set gamma=nan", "gamma is a number, not 'nan'"},
        {"--set gamma=1e999", "gamma is a number, not '1e999'"},
        {"--set anneal_lr=2", "anneal_lr is true or false, not '2'"},
        {"--set anneal_lr=1", "anneal_lr is true or false, not '1'"},
        // One value per name, and per meaning.
        {"--set gamma=0.9 --set gamma=0.8", "--set gamma is given twice"},
        {"--steps 1000 --set total_steps=2000", "--steps and --set total_steps both give the budget"},
        {"--no-early-stop --set early_stop=true", "--no-early-stop and --set early_stop both say whether to stop early"},
        {"--load a.ckpt --set gamma=0.9", "--set does nothing with --load"},
    };
    expect_refused(cases, false);
    // Taken: a change of every kind, in one run (what it changes: tests/set_flag_test.sh).
    const Outcome kinds = run("--quiet --eval-episodes 2 --set total_steps=1024 --set gamma=0.9 --set update_epochs=1 "
                              "--set anneal_lr=false --set clip_range=.25 --set learning_rate_actor=0x1p-9");
    EXPECT_EQ(kinds.status, 0) << kinds.err;
    EXPECT_NE(kinds.out.find("env_steps=1024 "), std::string::npos) << kinds.out;
}

TEST_F(Cli, HelpExitsZeroAndPrintsUsage) {
    const Outcome o = run("--help");
    EXPECT_EQ(o.status, 0);
    EXPECT_EQ(o.out.rfind("usage:", 0), 0u) << o.out;
    // The budget is the configuration's number, the preset's with --preset (it said "the program's").
    EXPECT_NE(o.out.find("(default 500000, rounded up\n                      to whole rollouts of 512 steps)"), std::string::npos) << o.out;
    const Outcome preset = run("--preset cleanrl --help");
    EXPECT_EQ(preset.status, 0);
    EXPECT_NE(preset.out.find("(default 499712, rounded up"), std::string::npos) << preset.out;
    for (const char* flag : {"--seed", "--steps", "--eval-episodes", "--save", "--load", "--csv", "--plot", "--replay", "--live-replay", "--no-early-stop", "--quiet"})
        EXPECT_NE(o.out.find(flag), std::string::npos) << flag;
    EXPECT_EQ(o.err, "");
}

TEST_F(Cli, LoadingAMissingFileExits1) {
    const std::string missing = path("nonexistent.ckpt");
    const Outcome o = run("--quiet --load " + shell_quote(missing));
    EXPECT_EQ(o.status, 1);
    EXPECT_NE(o.err.find("error"), std::string::npos) << o.err;
    EXPECT_NE(o.err.find(missing), std::string::npos) << o.err;
    EXPECT_EQ(o.out.find("result env="), std::string::npos) << o.out;
    if (!fs::exists("/nonexistent")) {  // the conventional path that never exists
        const Outcome root = run("--load /nonexistent");
        EXPECT_EQ(root.status, 1);
        EXPECT_NE(root.err.find("/nonexistent"), std::string::npos) << root.err;
        EXPECT_NE(root.err.find("cannot open"), std::string::npos) << root.err;
    }
}

// Standard output that cannot be written (a full disk) is a failure, not a silent success.
TEST_F(Cli, AFailedWriteOfTheResultExits1) {
    if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full here";
    const std::string err = path("stderr_full");
    const int raw = std::system((shell_quote(PPO_CARTPOLE_BIN) + " --steps 512 --eval-episodes 1 --quiet > /dev/full 2> " + shell_quote(err)).c_str());
    ASSERT_TRUE(WIFEXITED(raw));
    EXPECT_EQ(WEXITSTATUS(raw), 1);
    EXPECT_NE(read_text(err).find("writing the output failed"), std::string::npos) << read_text(err);
}

// Two different names of one existing file (a hard link, a symbolic link) are one file too.
TEST_F(Cli, TwoNamesOfOneFileAreRefused) {
    const std::string original = path("curve.csv"), hard = path("hard.csv"), soft = path("soft.csv");
    write_bytes(original, {'x'});
    fs::create_hard_link(original, hard);
    fs::create_symlink(original, soft);
    const Outcome by_hard_link = run("--csv " + shell_quote(original) + " --plot " + shell_quote(hard), true);
    EXPECT_EQ(by_hard_link.status, 2);
    EXPECT_NE(by_hard_link.out.find("--csv and --plot name the same file"), std::string::npos) << by_hard_link.out;
    const Outcome by_symlink = run("--save " + shell_quote(soft) + " --csv " + shell_quote(original), true);
    EXPECT_EQ(by_symlink.status, 2);
    EXPECT_NE(by_symlink.out.find("--save and --csv name the same file"), std::string::npos) << by_symlink.out;
    EXPECT_EQ(read_bytes(original), std::vector<char>{'x'});  // untouched
}

// Two spellings of one file that does not exist yet are one file too (issue 20: --save ck.bin
// --csv ./ck.bin wrote the CSV over the agent): ./, a folder's .., absolute against relative, a
// folder reached through a link.
TEST_F(Cli, TwoSpellingsOfOneNewFileAreRefused) {
    fs::create_directories(path("dir/sub"));
    fs::create_directory_symlink(path("dir"), path("link"));
    const std::string relative = fs::relative(path("dir/ck.bin")).string();
    const std::vector<std::pair<std::string, std::string>> cases{
        {"--save " + shell_quote(path("dir/ck.bin")) + " --csv " + shell_quote(path("dir/./ck.bin")), "--save and --csv"},
        {"--save " + shell_quote(path("dir/ck.bin")) + " --plot " + shell_quote(path("dir/sub/../ck.bin")), "--save and --plot"},
        {"--save " + shell_quote(relative) + " --stats " + shell_quote(path("dir/ck.bin")), "--save and --stats"},
        {"--csv " + shell_quote(path("link/ck.bin")) + " --replay " + shell_quote(path("dir/ck.bin")), "--csv and --replay"},
        {"--dashboard " + shell_quote(path("dir//ck.bin")) + " --live-replay " + shell_quote(path("dir/ck.bin")), "--dashboard and --live-replay"},
    };
    for (const auto& [args, flags] : cases) {
        SCOPED_TRACE(args);
        const Outcome o = run(args, true);
        EXPECT_EQ(o.status, 2) << o.out;
        EXPECT_NE(o.out.find(flags + " name the same file"), std::string::npos) << o.out;
        EXPECT_FALSE(fs::exists(path("dir/ck.bin")));
    }
}

// An output's name of 235 to 255 bytes is legal; its temporary, 21 characters longer, is not, and
// the save failed with "File name too long" (issue 20). Its temporary now keeps what fits.
TEST_F(Cli, ALongestLegalNameIsWritten) {
    for (std::size_t length : {235u, 250u, 255u}) {
        const std::string name = path(std::string(length - 4, 'n') + ".bin"), csv = path(std::string(length - 4, 'c') + ".csv");
        const Outcome o = run("--steps 512 --eval-episodes 1 --quiet --save " + shell_quote(name) + " --csv " + shell_quote(csv));
        EXPECT_EQ(o.status, 0) << length << ": " << o.err;
        EXPECT_TRUE(fs::exists(name)) << length;
        EXPECT_TRUE(fs::exists(csv)) << length;
        for (const auto& entry : fs::directory_iterator(dir))
            EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << "left behind: " << entry.path();
        fs::remove(name);
        fs::remove(csv);
    }
}

// A file replaced keeps its mode: a 0600 checkpoint stayed private only until the next save made
// it 0644 (issue 20).
TEST_F(Cli, AReplacedFileKeepsItsMode) {
    const std::string name = path("private.bin");
    write_bytes(name, {'x'});
    fs::permissions(name, fs::perms::owner_read | fs::perms::owner_write);
    const Outcome o = run("--steps 512 --eval-episodes 1 --quiet --save " + shell_quote(name));
    ASSERT_EQ(o.status, 0) << o.err;
    EXPECT_GT(fs::file_size(name), 1u);
    EXPECT_EQ(fs::status(name).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
}

// --render into a file (not a terminal): the frames one after another, without escape codes.
TEST_F(Cli, RenderIntoAFileWritesPlainFrames) {
    const Outcome o = run("--steps 512 --eval-episodes 1 --render --no-early-stop");
    ASSERT_EQ(o.status, 0) << o.err;
    EXPECT_EQ(o.out.find("\033["), std::string::npos) << "escape codes in a file";
    EXPECT_NE(o.out.find("step   1 "), std::string::npos);
    EXPECT_NE(o.out.find("step   2 "), std::string::npos);
}

TEST_F(Cli, LoadAndSaveTheSameFileIsRefused) {
    const Outcome o = run("--load " + shell_quote(path("a.ckpt")) + " --save " + shell_quote(path("a.ckpt")), true);
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.out.find("same file"), std::string::npos) << o.out;
}

const char* const kShortRun = "--steps 2048 --no-early-stop --quiet --eval-episodes 3 --seed 3";

TEST_F(Cli, ShortRunPrintsOneReproducibleResultLine) {
    const Outcome first = run(kShortRun);
    ASSERT_EQ(first.status, 0) << first.err;
    EXPECT_EQ(first.err, "");
    const std::vector<std::string> lines = lines_of(first.out);
    ASSERT_EQ(lines.size(), 1u) << first.out;
    const std::string& line = lines[0];
    EXPECT_EQ(line.rfind("result env=CartPole-v1 seed=3 ", 0), 0u) << line;

    std::map<std::string, std::string> kv;
    for (const auto& [k, v] : tokens_of(line)) kv[k] = v;
    for (const char* key : {"env", "seed", "env_steps", "updates", "train_seconds", "solved", "eval_episodes", "eval_mean", "eval_std"})
        EXPECT_EQ(kv.count(key), 1u) << "missing " << key << " in " << line;
    EXPECT_EQ(kv["eval_episodes"], "3");
    const long long env_steps = std::atoll(kv["env_steps"].c_str());
    const int updates = std::atoi(kv["updates"].c_str());
    // --no-early-stop: the whole budget, rounded up to whole rollouts of env_steps / updates steps.
    EXPECT_GE(updates, 1);
    EXPECT_EQ(env_steps % updates, 0);
    EXPECT_GE(env_steps, 2048);
    EXPECT_LT(env_steps - 2048, env_steps / updates);
    const double mean = std::atof(kv["eval_mean"].c_str());
    EXPECT_GE(mean, 1.0);
    EXPECT_LE(mean, 500.0);
    EXPECT_GE(std::atof(kv["eval_std"].c_str()), 0.0);
    EXPECT_TRUE(kv["solved"] == "0" || kv["solved"] == "1") << kv["solved"];
    EXPECT_EQ(kv["solved"] == "1", mean >= 475.0);

    // Again: the same line, but for the timings.
    const Outcome second = run(kShortRun);
    ASSERT_EQ(second.status, 0) << second.err;
    const std::vector<std::string> again = lines_of(second.out);
    ASSERT_EQ(again.size(), 1u) << second.out;
    auto without_timings = [](const std::string& l) {
        std::vector<std::pair<std::string, std::string>> kept;
        for (const auto& t : tokens_of(l))
            if (!is_timing(t.first)) kept.push_back(t);
        return kept;
    };
    EXPECT_EQ(without_timings(line), without_timings(again[0])) << line << "\n" << again[0];
    EXPECT_GE(without_timings(line).size(), 8u);  // env, seed, env_steps, updates, solved, eval_*
}

// What `make run` does: the program with its default constants and seed solves CartPole-v1,
// stopping early, well within its budget.
TEST_F(Cli, TheDefaultsSolveCartPole) {
    const Outcome o = run("--quiet");
    ASSERT_EQ(o.status, 0) << o.err;
    std::map<std::string, std::string> kv;
    for (const auto& [k, v] : tokens_of(o.out)) kv[k] = v;
    EXPECT_EQ(kv["solved"], "1") << o.out;
    EXPECT_GE(std::atof(kv["eval_mean"].c_str()), 475.0) << o.out;
    EXPECT_EQ(kv["eval_episodes"], "100");
    EXPECT_LT(std::atoll(kv["env_steps"].c_str()), 500000) << "it should stop early, not use the whole budget";
}

#ifdef PPO_ACROBOT_BIN
// What `make run-acrobot` does: ppo_acrobot with its defaults and seed 1 solves Acrobot-v1 (the
// final 100-episode evaluation's mean return at least -100), stopping early. About a second.
TEST_F(Cli, TheDefaultsSolveAcrobot) {
    program = PPO_ACROBOT_BIN;
    const Outcome o = run("--seed 1 --quiet");
    ASSERT_EQ(o.status, 0) << o.err;
    std::map<std::string, std::string> kv;
    for (const auto& [k, v] : tokens_of(o.out)) kv[k] = v;
    EXPECT_EQ(kv["env"], "Acrobot-v1") << o.out;
    EXPECT_EQ(kv["solved"], "1") << o.out;
    EXPECT_GE(std::atof(kv["eval_mean"].c_str()), -100.0) << o.out;
    EXPECT_EQ(kv["eval_episodes"], "100");
    EXPECT_LT(std::atoll(kv["env_steps"].c_str()), 500000) << "it should stop early, not use the whole budget";
}

// A program without presets says so (it said "unknown flag '--preset'").
TEST_F(Cli, APresetOnAProgramWithoutPresetsIsNamed) {
    program = PPO_ACROBOT_BIN;
    const Outcome o = run("--preset cleanrl");
    EXPECT_EQ(o.status, 2);
    EXPECT_NE(o.err.find("--preset: this program has no presets"), std::string::npos) << o.err;
}
#endif

TEST_F(Cli, SaveThenLoadGivesTheSameEvaluation) {
    const std::string ckpt = path("agent.ckpt");
    const Outcome saved = run(std::string(kShortRun) + " --save " + shell_quote(ckpt));
    ASSERT_EQ(saved.status, 0) << saved.err;
    ASSERT_TRUE(fs::exists(ckpt));
    for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    const Outcome loaded = run("--quiet --eval-episodes 3 --seed 3 --load " + shell_quote(ckpt));
    ASSERT_EQ(loaded.status, 0) << loaded.err;
    std::map<std::string, std::string> a, b;
    for (const auto& [k, v] : tokens_of(lines_of(saved.out).at(0))) a[k] = v;
    for (const auto& [k, v] : tokens_of(lines_of(loaded.out).at(0))) b[k] = v;
    ASSERT_EQ(a.count("eval_mean"), 1u);
    EXPECT_EQ(a["eval_mean"], b["eval_mean"]);
    EXPECT_EQ(a["eval_std"], b["eval_std"]);
    EXPECT_EQ(b["env_steps"], "0");  // nothing was trained
    EXPECT_EQ(b["updates"], "0");
    // The program's checkpoint is refused by a configuration of other sizes, as in (b).
    ppo_test::Agent<TinyCartPole> tiny(1);
    EXPECT_EQ(int(ppo::load_agent(tiny, ckpt).status), int(ppo::LoadStatus::OtherSizes));
    // A damaged checkpoint makes the program exit 1 and say why.
    std::vector<char> bytes = read_bytes(ckpt);
    bytes[bytes.size() / 2] ^= 0x40;
    write_bytes(ckpt, bytes);
    const Outcome damaged = run("--quiet --eval-episodes 3 --seed 3 --load " + shell_quote(ckpt));
    EXPECT_EQ(damaged.status, 1);
    EXPECT_NE(damaged.err.find("checksum"), std::string::npos) << damaged.err;
}

TEST_F(Cli, CsvAndPlot) {
    const std::string csv = path("curve.csv"), svg = path("curve.svg");
    const Outcome o = run(std::string(kShortRun) + " --csv " + shell_quote(csv) + " --plot " + shell_quote(svg));
    ASSERT_EQ(o.status, 0) << o.err;
    const std::vector<std::string> rows = lines_of(read_text(csv));
    ASSERT_GE(rows.size(), 2u);
    EXPECT_EQ(rows[0], "env_steps,episode,return");
    long long previous_steps = 0;
    for (std::size_t i = 1; i < rows.size(); ++i) {
        long long steps = 0;
        int episode = 0;
        double ret = 0;
        char tail = 0;
        ASSERT_EQ(std::sscanf(rows[i].c_str(), "%lld,%d,%lf%c", &steps, &episode, &ret, &tail), 3) << rows[i];
        EXPECT_EQ(episode, int(i));
        EXPECT_GE(steps, previous_steps);
        EXPECT_GE(ret, 1.0);
        EXPECT_LE(ret, 500.0);
        previous_steps = steps;
    }
    const std::string plot = read_text(svg);
    EXPECT_EQ(plot.rfind("<svg", 0), 0u) << plot.substr(0, 80);
    EXPECT_NE(plot.find("</svg>"), std::string::npos);
    EXPECT_NE(plot.find("<polyline"), std::string::npos);
    EXPECT_NE(plot.find("CartPole-v1"), std::string::npos);
    // --stats and --dashboard: one row per update, and one panel per statistic beside the returns.
    const std::string stats = path("stats.csv"), dashboard = path("dashboard.svg");
    const Outcome with_stats = run(std::string(kShortRun) + " --stats " + shell_quote(stats) + " --dashboard " + shell_quote(dashboard));
    ASSERT_EQ(with_stats.status, 0) << with_stats.err;
    EXPECT_EQ(lines_of(read_text(stats)).size(), 1u + 2048 / 512);  // the header, then 4 updates
    const std::string panels = read_text(dashboard);
    EXPECT_EQ(panels.rfind("<svg", 0), 0u);
    EXPECT_NE(panels.find("</svg>"), std::string::npos);
    std::size_t count = 0;
    for (std::size_t at = panels.find("<rect x="); at != std::string::npos; at = panels.find("<rect x=", at + 1)) ++count;
    EXPECT_EQ(count, 11u) << "the return curve and 10 statistics (approx_kl and old_approx_kl apart; no policy std: categorical)";
    for (const char* name : {"pg_loss", "v_loss", "entropy", "approx_kl", "clipfrac", "explained_variance", "grad_norm", "learning rate"})
        EXPECT_NE(panels.find(name), std::string::npos) << name;
    // An output in a missing folder is refused before training (exit 2), not found out after it.
    const Outcome bad = run(std::string(kShortRun) + " --csv " + shell_quote(path("missing/curve.csv")));
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("missing does not exist"), std::string::npos) << bad.err;
    EXPECT_EQ(bad.out.find("result env="), std::string::npos) << "it must not have trained: " << bad.out;
}

// --replay writes the final evaluation's first episode (tests/pictures_test.cpp checks its frames);
// a saved agent, loaded with the same seed, plays the same episode, so the file is the same.
TEST_F(Cli, ReplayWritesTheFirstEvaluationEpisodeAlsoWithLoad) {
    const std::string ckpt = path("agent.ckpt"), trained = path("trained.svg"), loaded = path("loaded.svg");
    const Outcome o = run(std::string(kShortRun) + " --save " + shell_quote(ckpt) + " --replay " + shell_quote(trained));
    ASSERT_EQ(o.status, 0) << o.err;
    const std::string svg = read_text(trained);
    EXPECT_EQ(svg.rfind("<svg", 0), 0u) << svg.substr(0, 80);
    EXPECT_NE(svg.find("<animateTransform"), std::string::npos);
    EXPECT_NE(svg.find("CartPole-v1, seed 3"), std::string::npos);
    for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    const Outcome again = run("--quiet --eval-episodes 3 --seed 3 --load " + shell_quote(ckpt) + " --replay " + shell_quote(loaded));
    ASSERT_EQ(again.status, 0) << again.err;
    EXPECT_EQ(read_text(loaded), svg) << "the loaded agent replays the same episode";
    // An unusable --replay is refused before training (exit 2), not found out after it.
    const Outcome bad = run(std::string(kShortRun) + " --replay " + shell_quote(path("missing/replay.svg")));
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.err.find("--replay: the folder"), std::string::npos) << bad.err;
    EXPECT_NE(bad.err.find("missing does not exist"), std::string::npos) << bad.err;
    EXPECT_EQ(bad.out.find("result env="), std::string::npos) << "it must not have trained: " << bad.out;
    EXPECT_FALSE(fs::exists(path("missing")));
}

}  // namespace

// ---- --graph: one sample's graph (tools/ppo_tools.hpp 2.2; tests/pictures_test.cpp checks the picture) ------

namespace {

// The result line's tokens but the timings.
std::vector<std::pair<std::string, std::string>> untimed(const std::string& line) {
    std::vector<std::pair<std::string, std::string>> kept;
    for (const auto& t : tokens_of(line))
        if (!is_timing(t.first)) kept.push_back(t);
    return kept;
}

std::string only_line(const Outcome& o) {
    const std::vector<std::string> lines = lines_of(o.out);
    EXPECT_EQ(lines.size(), 1u) << o.out;
    return lines.empty() ? "" : lines.back();
}

// Flags that choose what --graph draws, where they would choose nothing, are refused (exit 2, the
// flag named) before anything runs; so is --graph naming another output's file.
TEST_F(Cli, GraphFlagsThatWouldDoNothingAreRefused) {
    const std::string g = shell_quote(path("g.svg")), ckpt = shell_quote(path("a.ckpt"));
    const std::vector<std::pair<std::string, std::string>> cases{
        {"--graph-sample 3", "--graph-sample chooses what --graph draws: give --graph PATH too"},
        {"--graph-sample clipped", "--graph-sample chooses what --graph draws"},
        {"--graph-minibatch 2", "--graph-minibatch chooses what --graph draws: give --graph PATH too"},
        {"--graph-minibatch 1 --graph-sample 2", "--graph-sample chooses what --graph draws"},
        {"--load " + ckpt + " --graph " + g + " --graph-minibatch 2", "--graph-minibatch: with --load nothing is trained"},
        {"--load " + ckpt + " --graph " + g + " --graph-sample clipped", "--graph-sample clipped: with --load nothing is trained"},
        {"--graph " + g + " --save " + g, "--save and --graph name the same file"},
        {"--save " + g + " --graph " + shell_quote(path("./g.svg")), "--save and --graph name the same file"},
        {"--load " + ckpt + " --graph " + ckpt, "--load and --graph name the same file"},
        {"--graph " + g + " --replay " + g, "--replay and --graph name the same file"},
        {"--graph ''", "--graph needs a file name"},
        {"--graph", "--graph"},
        {"--graph " + g + " --graph " + g, "--graph is given twice"},
        {"--graph " + g + " --graph-minibatch 0", "--graph-minibatch needs a whole number from 1"},
        {"--graph " + g + " --graph-sample 0", "--graph-sample needs a whole number from 1"},
        {"--graph " + g + " --graph-sample some", "--graph-sample needs a whole number from 1"},
        {"--graph " + g + " --graph-sample", "--graph-sample"},
        {"--graph /dev/null", "--graph: /dev/null exists and is not a regular file"},
        {"--graph " + shell_quote(path("missing/g.svg")), "--graph: the folder"},
    };
    for (const auto& [args, message] : cases) {
        SCOPED_TRACE(args);
        const Outcome o = run(args, true);
        EXPECT_EQ(o.status, 2) << o.out;
        EXPECT_NE(o.out.find(message), std::string::npos) << o.out;
        EXPECT_NE(o.out.find("usage:"), std::string::npos) << o.out;
        EXPECT_EQ(o.out.find("result env="), std::string::npos) << "it must not have run: " << o.out;
        EXPECT_FALSE(fs::exists(path("g.svg")));
    }
    // Accepted with --load: the first minibatch named, a sample by number.
    const std::vector<std::string> accepted{"--graph-minibatch 1", "--graph-sample 7"};
    for (const std::string& flags : accepted) {
        std::vector<std::string> words{"ppo_cartpole", "--load", path("a.ckpt"), "--graph", path("g.svg")};
        std::istringstream in(flags);
        for (std::string w; in >> w;) words.push_back(w);
        std::vector<char*> argv;
        for (std::string& w : words) argv.push_back(w.data());
        argv.push_back(nullptr);
        const ppo::CommandLine c = ppo::read_command_line(int(words.size()), argv.data());
        EXPECT_EQ(c.error, "") << flags;
    }
}

// A sample past the minibatch (CartPole's has 512 / 4 = 128) is refused before training; a
// minibatch past the end of training (one update: 4 epochs of 4) is found out after it: the run
// says so, exits 1 and writes no file. The last minibatch and the last sample are drawn.
TEST_F(Cli, AGraphPastTheMinibatchOrTheTrainingIsAnError) {
    const std::string g = path("g.svg"), short_run = "--steps 512 --no-early-stop --quiet --eval-episodes 1 --graph " + shell_quote(g);
    const Outcome sample = run(short_run + " --graph-sample 129");
    EXPECT_EQ(sample.status, 2) << sample.err;
    EXPECT_NE(sample.err.find("--graph-sample 129: a minibatch has 128 samples"), std::string::npos) << sample.err;
    EXPECT_EQ(sample.out, "") << "it must not have trained";
    EXPECT_FALSE(fs::exists(g));
    // A minibatch past what the budget can reach is refused before training (it trained, then exited 1).
    const Outcome past = run(short_run + " --graph-minibatch 17");
    EXPECT_EQ(past.status, 2) << past.err;
    EXPECT_NE(past.err.find("error: --graph-minibatch 17: training has at most 16 minibatches (1 updates x 4 epochs x 4)"), std::string::npos) << past.err;
    EXPECT_EQ(past.out, "") << "it must not have trained";
    EXPECT_FALSE(fs::exists(g));
    // One the budget could reach but training does not (it stops early): said after training, exit 1.
    const Outcome early = run("--quiet --eval-episodes 1 --graph " + shell_quote(g) + " --graph-minibatch 15000");
    EXPECT_EQ(early.status, 1) << early.err;
    EXPECT_NE(early.err.find("before the chosen minibatch"), std::string::npos) << early.err;
    EXPECT_NE(early.err.find(g + " was not written"), std::string::npos) << early.err;
    EXPECT_NE(early.out.find("result env="), std::string::npos) << "the run itself is reported: " << early.out;
    EXPECT_FALSE(fs::exists(g));
    for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    const Outcome last = run(short_run + " --graph-minibatch 16 --graph-sample 128");
    EXPECT_EQ(last.status, 0) << last.err;
    const std::string svg = read_text(g);
    EXPECT_EQ(svg.rfind("<svg", 0), 0u) << svg.substr(0, 80);
    EXPECT_NE(svg.find("update 1, epoch 4, minibatch 4 of 4 (minibatch 16 of training), sample 128 of 128"), std::string::npos);
}

// --graph draws on the side: the result line (but its timings) and every update's statistics are
// those of the same run without it, for a chosen sample and for the first clipped one, for the
// Categorical CartPole and the Gaussian Pendulum.
TEST_F(Cli, GraphChangesNoNumbers) {
    struct Case { const char* program; std::string run, graph; };
    const std::vector<Case> cases{
        {PPO_CARTPOLE_BIN, kShortRun, "--graph-minibatch 6 --graph-sample 17"},
        {PPO_CARTPOLE_BIN, kShortRun, "--graph-sample clipped --graph-minibatch 5"},
        {PPO_CARTPOLE_BIN, kShortRun, ""},
        {PPO_PENDULUM_BIN, "--steps 4096 --quiet --eval-episodes 1 --seed 2", "--graph-minibatch 20 --graph-sample 3"},
    };
    for (std::size_t c = 0; c < cases.size(); ++c) {
        SCOPED_TRACE(std::string(cases[c].program) + " " + cases[c].run + " " + cases[c].graph);
        program = cases[c].program;
        const std::string n = std::to_string(c), without = path("without" + n + ".csv"), with = path("with" + n + ".csv"), g = path("g" + n + ".svg");
        const Outcome a = run(cases[c].run + " --stats " + shell_quote(without));
        const Outcome b = run(cases[c].run + " --stats " + shell_quote(with) + " --graph " + shell_quote(g) + " " + cases[c].graph);
        ASSERT_EQ(a.status, 0) << a.err;
        ASSERT_EQ(b.status, 0) << b.err;
        EXPECT_EQ(untimed(only_line(a)), untimed(only_line(b))) << a.out << b.out;
        EXPECT_GE(untimed(only_line(b)).size(), 8u);
        const std::string stats = read_text(without);
        EXPECT_GE(lines_of(stats).size(), 2u);
        EXPECT_EQ(read_text(with), stats) << "--stats differs with --graph";
        const std::string svg = read_text(g);
        EXPECT_EQ(svg.rfind("<svg", 0), 0u) << svg.substr(0, 80);
        EXPECT_NE(svg.find("<g class='layer'"), std::string::npos);
        if (cases[c].graph.find("clipped") != std::string::npos) {
            EXPECT_NE(svg.find("clipped. The policy loss took -A clamp(r)"), std::string::npos);
        }
    }
}

// --load X --graph G draws from a fresh rollout on a copy of the agent: the loaded agent is
// evaluated as it was loaded, so the result line is --load X's.
// A checkpoint that loads (its checksum right, every number finite) but whose loss is not finite:
// --graph draws it, and the run exits 1, as training does when its loss is not finite.
TEST_F(Cli, GraphWithLoadOfAnAgentWhoseLossIsNotFiniteExits1) {
    const std::string ckpt = path("agent.ckpt"), huge = path("huge.ckpt"), g = path("g.svg");
    ASSERT_EQ(run(std::string(kShortRun) + " --save " + shell_quote(ckpt)).status, 0);
    std::vector<char> bytes = read_bytes(ckpt);
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 12, 4);
    const std::size_t params_at = 16 + 4 * std::size_t(count);
    const std::size_t stats_at = bytes.size() - 8 - 8 * (2 * 4 + 1);  // CartPole's 4 means, 4 variances, a count
    const double big = 1e300;
    for (std::size_t at = params_at; at < stats_at; at += 8) std::memcpy(bytes.data() + at, &big, 8);  // every weight
    const std::uint64_t sum = ppo::fnv1a(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size() - 8);
    std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
    write_bytes(huge, bytes);
    const Outcome drawn = run("--quiet --eval-episodes 2 --load " + shell_quote(huge) + " --graph " + shell_quote(g));
    EXPECT_EQ(drawn.status, 1) << drawn.err;
    EXPECT_NE(drawn.err.find("is not finite"), std::string::npos) << drawn.err;
}

// Past a file size limit (ulimit -f) the writes fail cleanly: exit 1, said, no temporary left (the
// program was killed by SIGXFSZ, exit 153, and left its graph's temporary).
TEST_F(Cli, AFileSizeLimitFailsTheWritesCleanly) {
    const std::string g = path("uf.svg"), ckpt = path("uf.ckpt");
    const std::string command = "sh -c 'ulimit -f 20; exec \"$0\" \"$@\"' " + shell_quote(program) + " " + kShortRun +
                                " --graph " + shell_quote(g) + " --save " + shell_quote(ckpt) + " > " + shell_quote(path("out")) +
                                " 2> " + shell_quote(path("err"));
    const int raw = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(raw)) << command;
    EXPECT_EQ(WEXITSTATUS(raw), 1) << read_text(path("err"));
    EXPECT_NE(read_text(path("err")).find("error: "), std::string::npos);
    for (const auto& entry : fs::directory_iterator(dir))
        EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << "left behind: " << entry.path();
}

#ifdef PPO_PENDULUM_BIN
// A checkpoint a preset saved loads in the program that wrote it: with --preset, and with --load
// alone where its sizes are one preset's (CartPole's cleanrl); where two presets of other settings
// have its sizes (Pendulum's cleanrl and rltools-tanh), --load alone says which to give. (Was:
// "made for other sizes", and --preset refused with --load.)
TEST_F(Cli, APresetsCheckpointLoadsInTheProgramThatSavedIt) {
    auto eval_of = [](const std::string& out) {  // the final evaluation's tokens
        const std::size_t from = out.find(" eval_episodes="), to = out.find(" rollout_us_per_step=");
        return from == std::string::npos || to == std::string::npos ? out : out.substr(from, to - from);
    };
    const std::string ckpt = path("preset.ckpt");
    const Outcome trained = run("--preset cleanrl --steps 2048 --quiet --eval-episodes 5 --save " + shell_quote(ckpt));
    ASSERT_EQ(trained.status, 0) << trained.err;
    for (const std::string how : {"", "--preset cleanrl "}) {
        SCOPED_TRACE(how);
        const Outcome loaded = run(how + "--eval-episodes 5 --load " + shell_quote(ckpt));
        ASSERT_EQ(loaded.status, 0) << loaded.err;
        EXPECT_EQ(eval_of(loaded.out), eval_of(trained.out)) << "the same agent, evaluated the same";
        if (how.empty()) {
            EXPECT_NE(loaded.out.find("has the sizes of --preset cleanrl: loaded as that"), std::string::npos) << loaded.out;
        }
    }
    program = PPO_PENDULUM_BIN;
    for (const std::string preset : {"cleanrl", "rltools-tanh"}) {
        SCOPED_TRACE(preset);
        const Outcome saved = run("--preset " + preset + " --steps 4096 --quiet --eval-episodes 3 --save " + shell_quote(ckpt));
        ASSERT_EQ(saved.status, 0) << saved.err;
        const Outcome named = run("--preset " + preset + " --quiet --eval-episodes 3 --load " + shell_quote(ckpt));
        ASSERT_EQ(named.status, 0) << named.err;
        EXPECT_EQ(eval_of(named.out), eval_of(saved.out));
        const Outcome alone = run("--quiet --eval-episodes 3 --load " + shell_quote(ckpt));
        EXPECT_EQ(alone.status, 2) << alone.out;
        EXPECT_NE(alone.err.find("its sizes are those of --preset cleanrl and --preset rltools-tanh, which evaluate differently"), std::string::npos)
            << alone.err;
    }
}
#endif

// A checkpoint written before still loads, and gives the result line recorded when it was written
// (tests/checkpoints/: ./ppo_cartpole --steps 2048 --no-early-stop --seed 3 --eval-episodes 5 --save,
// then --load's line without its timings). A change to the format or its checksum that would
// refuse every agent saved so far fails here first.
TEST_F(Cli, ACheckpointWrittenBeforeLoadsAndGivesItsRecordedResult) {
    const std::string folder = std::string(PPO_SOURCE_DIR) + "/tests/checkpoints/";
    const Outcome loaded = run("--quiet --seed 3 --eval-episodes 5 --load " + shell_quote(folder + "cartpole_seed3_2048.ckpt"));
    ASSERT_EQ(loaded.status, 0) << loaded.err;
    const std::vector<std::string> recorded = lines_of(read_text(folder + "cartpole_seed3_2048.result"));
    ASSERT_EQ(recorded.size(), 1u);
    EXPECT_EQ(untimed(only_line(loaded)), untimed(recorded[0]));
}

// --export after training and after --load: the same header (what made it aside), a C99 program's
// whole source with what the flags say in its first lines.
TEST_F(Cli, ExportWritesTheActorAsAHeaderAfterTrainingOrLoading) {
    const std::string ckpt = path("agent.ckpt"), trained = path("trained.h"), loaded = path("loaded.h");
    const Outcome train = run(std::string(kShortRun) + " --save " + shell_quote(ckpt) + " --export " + shell_quote(trained));
    ASSERT_EQ(train.status, 0) << train.err;
    const Outcome load = run("--quiet --eval-episodes 3 --seed 3 --load " + shell_quote(ckpt) + " --export " + shell_quote(loaded));
    ASSERT_EQ(load.status, 0) << load.err;
    const std::string a = read_text(trained), b = read_text(loaded);
    EXPECT_EQ(a.rfind("/* " + std::string(PPO_CARTPOLE_BIN) + " --seed 3, on CartPole-v1: trained 2048 steps in 4 updates;", 0), 0u) << a.substr(0, 200);
    EXPECT_EQ(b.rfind("/* " + std::string(PPO_CARTPOLE_BIN) + " --seed 3, on CartPole-v1: loaded from " + ckpt + ";", 0), 0u) << b.substr(0, 200);
    EXPECT_NE(a.find("#define PPO_POLICY_ACTION_SIZE 2\n"), std::string::npos);
    EXPECT_EQ(a.substr(a.find("#ifndef PPO_POLICY_H")), b.substr(b.find("#ifndef PPO_POLICY_H"))) << "the same actor";
    EXPECT_EQ(std::system(("gcc -std=c99 -Wall -Wextra -pedantic -Werror -fsyntax-only -x c " + shell_quote(trained)).c_str()), 0);
}

TEST_F(Cli, GraphWithLoadEvaluatesTheLoadedAgentUnchanged) {
    const std::string ckpt = path("agent.ckpt"), g = path("g.svg");
    ASSERT_EQ(run(std::string(kShortRun) + " --save " + shell_quote(ckpt)).status, 0);
    const std::string load = "--quiet --eval-episodes 3 --seed 3 --load " + shell_quote(ckpt);
    const Outcome plain = run(load);
    ASSERT_EQ(plain.status, 0) << plain.err;
    for (const std::string graph : {"", " --graph-sample 128", " --graph-minibatch 1 --graph-sample 2"}) {
        SCOPED_TRACE(graph);
        fs::remove(g);
        const Outcome drawn = run(load + " --graph " + shell_quote(g) + graph);
        ASSERT_EQ(drawn.status, 0) << drawn.err;
        EXPECT_EQ(only_line(drawn), only_line(plain)) << "even the timings: nothing was trained for the result line";
        EXPECT_EQ(untimed(only_line(drawn)), untimed(only_line(plain)));
        const std::string svg = read_text(g);
        EXPECT_EQ(svg.rfind("<svg", 0), 0u) << svg.substr(0, 80);
        EXPECT_NE(svg.find("a fresh rollout of " + ckpt + ": update 1, epoch 1, minibatch 1 of 4"), std::string::npos);
    }
    EXPECT_EQ(read_bytes(ckpt).empty(), false);
}

}  // namespace
