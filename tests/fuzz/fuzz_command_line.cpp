// A fuzz target for the command line: any argument list at all must be read or refused cleanly,
// with no crash, no hang and no undefined behaviour, and whatever is accepted must be usable.
//
//   make fuzz                        libFuzzer (clang++), FUZZ_SECONDS per target, from the corpus
//   build/fuzz_command_line DIR      replays every file in DIR (CTest does this with the corpus)
//
// An input is the arguments after the program's name, separated by NUL bytes (at most 32 of
// them). tests/fuzz/corpus/command_line/ holds real command lines, good and bad, written so.
// Reading checks that an output's folder is writable by creating a temporary there and removing it
// at once (make fuzz runs in build/fuzz/command_line/), so nothing is left behind.
#include "ppo.hpp"
#define PPO_TOOLS_IMPLEMENTATION  // a program of one file: the tools' plain functions here
#include "tools/ppo_tools.hpp"

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

const std::vector<std::string> presets{"rltools", "cleanrl"};

// What an accepted command line must satisfy; anything else is a bug in the reader.
void check_accepted(const ppo::Options& o) {
    if (o.eval_episodes < 1 || o.eval_episodes > 1000000) std::abort();
    if (o.steps != -1 && (o.steps < 1 || o.steps > (1LL << 40))) std::abort();
    if (o.seed > (std::uint64_t(1) << 62)) std::abort();
    if (o.render && o.quiet) std::abort();
    if (!o.preset.empty() && std::find(presets.begin(), presets.end(), o.preset) == presets.end()) std::abort();
    const std::string* files[] = {&o.load_path, &o.save_path, &o.csv_path, &o.plot_path, &o.stats_path,
                                  &o.dashboard_path, &o.replay_path, &o.live_replay_path, &o.graph_path, &o.export_path};
    for (const std::string* a : files)
        for (const std::string* b : files)
            if (a != b && !a->empty() && *a == *b) std::abort();  // two flags naming one file
    if (!o.load_path.empty() && (o.steps != -1 || !o.csv_path.empty() || !o.plot_path.empty() || !o.stats_path.empty() ||
                                 !o.dashboard_path.empty() || !o.live_replay_path.empty() || !o.early_stop))
        std::abort();  // flags that do nothing with --load
    // --graph-sample and --graph-minibatch only with --graph; with --load, the first minibatch, a sample by number.
    if (o.graph_sample < 0 || o.graph_sample > 1000000 || o.graph_minibatch < 1 || o.graph_minibatch > (1LL << 40)) std::abort();
    if (o.graph_path.empty() && (o.graph_sample != 1 || o.graph_minibatch != 1)) std::abort();
    if (!o.load_path.empty() && (o.graph_minibatch != 1 || o.graph_sample == 0)) std::abort();
    // --set: each a known name, once, its value of the field's kind (the table takes it again), never with --load.
    if (!o.load_path.empty() && !o.settings.empty()) std::abort();
    std::vector<std::string> names;
    for (const std::string& given : o.settings) {
        const std::size_t equals = given.find('=');
        if (equals == std::string::npos) std::abort();
        const ppo::HyperparameterField* field = ppo::hyperparameter_field(given.substr(0, equals));
        if (!field) std::abort();
        ppo::Hyperparameters h{};
        if (!field->set(h, given.substr(equals + 1)).empty()) std::abort();
        if (std::find(names.begin(), names.end(), field->name) != names.end()) std::abort();
        names.push_back(field->name);
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::vector<std::string> words{"ppo_fuzz"};
    std::string word;
    for (std::size_t i = 0; i < size && words.size() <= 32; ++i) {
        if (data[i] == 0) { words.push_back(word); word.clear(); }
        else word += char(data[i]);
    }
    if (size > 0 && words.size() <= 32) words.push_back(word);  // the last word (empty input: no arguments)
    std::vector<char*> argv;
    for (std::string& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    const ppo::CommandLine command_line = ppo::read_command_line(int(words.size()), argv.data(), presets);
    if (command_line.help) return 0;
    if (!command_line.error.empty()) return 0;  // refused, with a reason
    check_accepted(command_line.options);
    return 0;
}

#include "replay_main.hpp"  // without libFuzzer: a main() that replays files
