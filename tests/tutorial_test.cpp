// The tutorial checks itself: every code block that says it quotes a project file must be that
// file's text, and every command the reader is told to run must be one that exists.
//
// For each markdown file (tutorial/*.md and README.md; each is its own test case, named after it):
//  (a) a fenced block whose info string carries `file=X` (```cpp file=ppo.hpp) must appear in X
//      verbatim: whole consecutive lines, same indentation. A failure names the markdown file, its
//      chapter and section, and the first line of the block that does not match.
//  (b) commands, in ```sh / ```bash / ```shell / ```console blocks (and untagged ones) and in inline
//      `code` spans, that start with `make`, `./ppo_...` or `tutorial/experiment.sh`:
//        make T...                     every T is a target of the Makefile
//        ./ppo_cartpole ARGS           every --flag (and --preset NAME) is one the built program
//        ./ppo_pendulum ARGS           lists in --help, and the program accepts ARGS as a whole
//        ./ppo_acrobot ARGS            (the same)
//        tutorial/experiment.sh P N=V  P exists, and every N is a `static constexpr ... N =` that
//                                      experiment.sh can change in P; flags after -- as above
//                                      (the bare name, without arguments, must only exist)
//      Leading assignments (SEEDS="1 2 3" ...), pipes, && and redirections are understood; other
//      commands (cmake, g++, cd, ...) are not checked.
// PPO_EXTRA_MARKDOWN=/a/file.md (or a folder of them) checks those files too, each its own case
// named extra_FILE. Run build/ppo_tests with it directly: ctest keeps the test list it discovered
// until the test binary is rebuilt, so an environment variable set for a later ctest run is not seen.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "markdown.hpp"

#include <sys/wait.h>  // WIFEXITED, WEXITSTATUS: pclose's status (POSIX, as popen)

namespace {

namespace fs = std::filesystem;

// ---- files -----------------------------------------------------------------------------------------

std::vector<std::string> read_lines(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + path.string());
    std::stringstream all;
    all << in.rdbuf();
    return markdown::split_lines(all.str());
}

using markdown::starts_with;
using markdown::shell_quote;
using markdown::trim;

// ---- markdown: fenced blocks and inline code spans ---------------------------------------------------

struct Block {
    int line = 0;                     // 1-based line of the opening fence
    std::string language;             // the info string's first word
    std::string file;                 // its file=X attribute, if any
    std::vector<std::string> content;
    std::string chapter, section;     // the file's first heading, and the nearest heading above
};

struct Span {
    int line = 0;
    std::string text;
    std::string chapter, section;
};

struct Markdown {
    std::vector<Block> blocks;
    std::vector<Span> spans;
    std::vector<std::string> problems;  // malformed markdown (an unclosed fence)
};

Markdown parse_markdown(const std::vector<std::string>& lines) {
    Markdown md;
    std::string chapter, section;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        const std::string& line = lines[i];
        markdown::Fence fence;
        if (markdown::read_fence(lines, i, fence)) {
            Block b;
            b.line = fence.line;
            b.chapter = chapter;
            b.section = section;
            std::istringstream info(fence.info);
            std::string word;
            if (info >> word) b.language = word;
            while (info >> word)
                if (starts_with(word, "file=")) b.file = word.substr(5);
            if (starts_with(b.language, "file=")) { b.file = b.language.substr(5); b.language.clear(); }
            b.content = std::move(fence.content);
            if (!fence.closed) md.problems.push_back("line " + std::to_string(b.line) + ": the fence opened here is never closed");
            md.blocks.push_back(std::move(b));
            continue;
        }
        if (starts_with(line, "#")) {
            const std::size_t hashes = line.find_first_not_of('#');
            if (hashes != std::string::npos && line[hashes] == ' ') {
                const std::string title = trim(line.substr(hashes));
                if (chapter.empty()) chapter = title;
                section = title;
            }
        }
        // Inline code spans: a run of n backticks up to the next run of exactly n.
        for (std::size_t p = 0; p < line.size();) {
            if (line[p] != '`') { ++p; continue; }
            std::size_t n = 0;
            while (p + n < line.size() && line[p + n] == '`') ++n;
            std::size_t q = p + n;
            bool found = false;
            while (q < line.size()) {
                if (line[q] != '`') { ++q; continue; }
                std::size_t r = 0;
                while (q + r < line.size() && line[q + r] == '`') ++r;
                if (r == n) { found = true; break; }
                q += r;
            }
            if (!found) break;
            md.spans.push_back({int(i) + 1, trim(line.substr(p + n, q - p - n)), chapter, section});
            p = q + n;
        }
    }
    return md;
}

std::string where(const std::string& md_name, int line, const std::string& chapter, const std::string& section) {
    std::string s = md_name + ":" + std::to_string(line);
    if (!chapter.empty()) s += " (chapter \"" + chapter + "\"";
    if (!section.empty() && section != chapter) s += ", section \"" + section + "\"";
    if (!chapter.empty()) s += ")";
    return s;
}

// ---- (a) quoted code is verbatim ---------------------------------------------------------------------

// Problems with one quoting block; none when its lines appear, consecutive, in the file.
std::vector<std::string> check_quote(const Block& b, const std::string& md_name, const fs::path& root) {
    const std::string at = where(md_name, b.line, b.chapter, b.section);
    const fs::path path = root / b.file;
    if (b.file.empty()) return {at + ": file= names no file"};
    if (!fs::is_regular_file(path)) return {at + ": the block quotes " + b.file + ", which is not a file of the project"};
    if (b.content.empty()) return {at + ": the block quoting " + b.file + " is empty"};
    const std::vector<std::string> source = read_lines(path);
    const std::vector<std::string>& quote = b.content;
    // The start in the source where the most leading lines of the quote match.
    std::size_t best_len = 0, best_start = 0;
    for (std::size_t s = 0; s < source.size(); ++s) {
        std::size_t k = 0;
        while (k < quote.size() && s + k < source.size() && source[s + k] == quote[k]) ++k;
        if (k == quote.size()) return {};
        if (k > best_len) { best_len = k; best_start = s; }
    }
    const std::string bad = quote[best_len];
    std::ostringstream msg;
    msg << at << ": the block quoting " << b.file << " is not verbatim. Its line " << best_len + 1 << " (markdown line "
        << b.line + 1 + int(best_len) << ") does not match:\n    |" << bad << "|\n";
    if (best_len == 0) {
        msg << "  that line appears nowhere in " << b.file;
    } else {
        msg << "  its first " << best_len << " line(s) match " << b.file << ":" << best_start + 1 << "-" << best_start + best_len;
        if (best_start + best_len < source.size())
            msg << ", and the next line of " << b.file << " (" << best_start + best_len + 1 << ") is:\n    |" << source[best_start + best_len] << "|";
        else
            msg << ", where " << b.file << " ends";
    }
    for (std::size_t s = 0; s < source.size(); ++s)
        if (source[s] != bad && trim(source[s]) == trim(bad) && !trim(bad).empty()) {
            msg << "\n  (" << b.file << ":" << s + 1 << " has the same text with other indentation)";
            break;
        }
    return {msg.str()};
}

// ---- (b) commands exist ------------------------------------------------------------------------------

// Shell words of a command line, split into simple commands at && || ; | &, with quotes removed,
// redirections and comments dropped. Enough shell for the commands a tutorial shows.
std::vector<std::vector<std::string>> simple_commands(const std::string& line) {
    std::vector<std::vector<std::string>> commands(1);
    std::string word;
    bool in_word = false, quoted = false;
    auto finish = [&] {
        if (!in_word) return;
        commands.back().push_back(quoted ? "\x01" + word : word);  // \x01 marks a word that had quotes
        word.clear();
        in_word = quoted = false;
    };
    for (std::size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (c == '\'' || c == '"') {
            const std::size_t close = line.find(c, i + 1);
            const std::size_t end = close == std::string::npos ? line.size() : close;
            word += line.substr(i + 1, end - i - 1);
            in_word = quoted = true;
            i = end;
        } else if (c == '\\' && i + 1 < line.size()) {
            word += line[++i];
            in_word = true;
        } else if (c == ' ' || c == '\t') {
            finish();
        } else if (c == '#' && !in_word) {
            break;
        } else if (c == '&' || c == '|' || c == ';') {
            if (c == '&' && in_word && !word.empty() && word.back() == '>') { word += c; continue; }  // 2>&1
            finish();
            if (i + 1 < line.size() && line[i + 1] == c) ++i;
            commands.emplace_back();
        } else {
            word += c;
            in_word = true;
        }
    }
    finish();
    // Drop redirections: `> f`, `2> f`, `>> f`, `< f`, and attached forms like `2>&1`, `>f`.
    static const std::regex redirect(R"(^[0-9]*(>>?|<)(&?[0-9]*|.*)$)");
    std::vector<std::vector<std::string>> out;
    for (auto& words : commands) {
        std::vector<std::string> kept;
        for (std::size_t k = 0; k < words.size(); ++k) {
            std::smatch m;
            if (words[k][0] != '\x01' && std::regex_match(words[k], m, redirect)) {
                if (m[2].length() == 0) ++k;  // the target is the next word
                continue;
            }
            kept.push_back(words[k][0] == '\x01' ? words[k].substr(1) : words[k]);
        }
        if (!kept.empty()) out.push_back(kept);
    }
    return out;
}

bool is_assignment(const std::string& w) {
    static const std::regex assignment(R"(^[A-Za-z_][A-Za-z0-9_]*=.*$)");
    return std::regex_match(w, assignment);
}

// The Makefile's targets: every `name ...:` rule line, and the names declared .PHONY.
std::set<std::string> makefile_targets(const fs::path& makefile) {
    std::set<std::string> targets;
    static const std::regex rule(R"(^([A-Za-z0-9_./-][A-Za-z0-9_./ -]*):([^=]|$).*)");
    for (const std::string& line : read_lines(makefile)) {
        std::smatch m;
        if (!std::regex_match(line, m, rule)) continue;
        const bool phony = trim(m[1].str()) == ".PHONY";
        std::istringstream rest(phony ? line.substr(line.find(':') + 1) : m[1].str());
        for (std::string name; rest >> name;)
            if (name.find('%') == std::string::npos) targets.insert(name);
    }
    return targets;
}

struct RunResult {
    int status = -1;
    std::string output;
};

RunResult run(const std::string& command) {
    RunResult r;
    std::FILE* pipe = popen((command + " 2>&1 < /dev/null").c_str(), "r");
    if (!pipe) return r;
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) r.output.append(buffer, n);
    const int raw = pclose(pipe);
    r.status = (raw != -1 && WIFEXITED(raw)) ? WEXITSTATUS(raw) : -1;
    return r;
}

// What a program's --help says it accepts: its flags, and the names --preset takes.
struct ProgramFlags {
    std::string binary;
    bool known = false;  // the binary exists and printed a usage
    std::set<std::string> flags;
    std::set<std::string> presets;
};

const ProgramFlags& program_flags(const std::string& program) {  // "ppo_cartpole", "ppo_pendulum", "ppo_acrobot"
    static std::map<std::string, ProgramFlags> cache;
    auto found = cache.find(program);
    if (found != cache.end()) return found->second;
    ProgramFlags p;
#ifdef PPO_CARTPOLE_BIN
    if (program == "ppo_cartpole") p.binary = PPO_CARTPOLE_BIN;
#endif
#ifdef PPO_PENDULUM_BIN
    if (program == "ppo_pendulum") p.binary = PPO_PENDULUM_BIN;
#endif
#ifdef PPO_ACROBOT_BIN
    if (program == "ppo_acrobot") p.binary = PPO_ACROBOT_BIN;
#endif
    if (!p.binary.empty() && fs::is_regular_file(p.binary)) {
        const RunResult help = run(shell_quote(p.binary) + " --help");
        std::istringstream lines(help.output);
        static const std::regex flag_line(R"(^\s+(--[a-z][a-z-]*)\b.*$)");
        for (std::string line; std::getline(lines, line);) {
            std::smatch m;
            if (!std::regex_match(line, m, flag_line)) continue;
            p.flags.insert(m[1]);
            const std::size_t colon = line.find(':');
            if (m[1] == "--preset" && colon != std::string::npos) {
                std::istringstream names(line.substr(colon + 1));
                for (std::string name; names >> name;) p.presets.insert(name);
            }
        }
        p.known = help.status == 0 && !p.flags.empty();
    }
    return cache.emplace(program, p).first->second;
}

std::string joined(const std::set<std::string>& names) {
    std::string s;
    for (const std::string& n : names) s += (s.empty() ? "" : " ") + n;
    return s;
}

// The flags given to ppo_cartpole / ppo_pendulum / ppo_acrobot: each listed by --help, and the whole argument
// list accepted by the program's own parser (run with --help appended, which exits 0 only once
// every earlier flag and value parsed).
std::vector<std::string> check_program_args(const std::string& program, const std::vector<std::string>& args) {
    const ProgramFlags& p = program_flags(program);
    if (!p.known) return {"./" + program + " is not a program of the project (or its --help printed no flags)"};
    std::vector<std::string> problems;
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (!starts_with(args[i], "-")) continue;
        if (!p.flags.count(args[i])) {
            problems.push_back("./" + program + " has no flag " + args[i] + " (its --help lists: " + joined(p.flags) + ")");
        } else if (args[i] == "--preset") {
            if (i + 1 >= args.size() || !p.presets.count(args[i + 1]))
                problems.push_back("./" + program + " --preset takes one of: " + joined(p.presets) +
                                   (i + 1 < args.size() ? ", not " + args[i + 1] : ""));
        }
    }
    if (!problems.empty()) return problems;
    std::string command = shell_quote(p.binary);
    for (const std::string& a : args) command += " " + shell_quote(a);
    const RunResult r = run(command + " --help");
    if (r.status != 0)
        problems.push_back("./" + program + " refuses these arguments (exit " + std::to_string(r.status) + "): " +
                           r.output.substr(0, r.output.find('\n')));
    return problems;
}

// A constant that tutorial/experiment.sh can change in `program`: one its first configuration
// struct lists (from the first line to the first line that is `};`), alone on its line, whose value
// experiment.sh replaces up to the `;`; or one it does not list but inherits, a constant of
// ppo::Defaults or ppo::ContinuousDefaults (`defaults`: ppo.hpp's lines), which experiment.sh adds.
bool is_a_default(const std::vector<std::string>& defaults, const std::string& name) {
    const std::regex declaration("static constexpr [a-z: ]+ (" + name + "|[a-z_]+ = [^,;]+, " + name + ") = ");
    bool inside = false;
    for (const std::string& line : defaults) {
        if (starts_with(line, "struct Defaults") || starts_with(line, "struct ContinuousDefaults")) inside = true;
        else if (starts_with(line, "};")) inside = false;
        else if (inside && std::regex_search(line, declaration)) return true;
    }
    return false;
}
std::string check_constant(const std::vector<std::string>& source, const std::string& program, const std::string& name,
                           const std::vector<std::string>& defaults) {
    static const std::regex identifier(R"(^[A-Za-z_][A-Za-z0-9_]*$)");
    if (!std::regex_match(name, identifier)) return "'" + name + "' is not a constant's name";
    const std::regex declaration("static constexpr [a-z: ]+ " + name + " = ");
    bool in_first_struct = true;
    for (std::size_t i = 0; i < source.size(); ++i) {
        std::smatch m;
        if (std::regex_search(source[i], m, declaration)) {
            if (!in_first_struct)
                return "the constant " + name + " is at " + program + ":" + std::to_string(i + 1) +
                       ", after the first configuration struct, where experiment.sh does not change it";
            const std::string rest = source[i].substr(std::size_t(m.position(0) + m.length(0)));
            const std::string value = rest.substr(0, rest.find(';'));
            if (value.find(',') != std::string::npos)
                return "the constant " + name + " shares " + program + ":" + std::to_string(i + 1) +
                       " with other constants; experiment.sh replaces everything up to the ';' and would delete them";
            return "";
        }
        if (starts_with(source[i], "};")) in_first_struct = false;
    }
    if (is_a_default(defaults, name)) return "";
    return "no `static constexpr ... " + name + " = ` in " + program + " or in ppo::Defaults";
}

std::vector<std::string> check_experiment(const std::vector<std::string>& args, const fs::path& root) {
    if (!fs::is_regular_file(root / "tutorial" / "experiment.sh")) return {"tutorial/experiment.sh does not exist"};
    if (args.empty()) return {};  // the script named, not run
    if (args[0] == "--") return {"tutorial/experiment.sh needs a program (ppo_cartpole.cpp or ppo_pendulum.cpp) first"};
    const std::string& program = args[0];
    if (!fs::is_regular_file(root / program)) return {"tutorial/experiment.sh " + program + ": no such file in the project"};
    const std::vector<std::string> source = read_lines(root / program);
    const std::vector<std::string> defaults = read_lines(root / "ppo.hpp");
    std::vector<std::string> problems;
    std::size_t i = 1;
    for (; i < args.size() && args[i] != "--"; ++i) {
        const std::size_t eq = args[i].find('=');
        if (eq == std::string::npos || eq + 1 == args[i].size()) {
            problems.push_back("tutorial/experiment.sh takes NAME=VALUE before --, not '" + args[i] + "'");
            continue;
        }
        const std::string problem = check_constant(source, program, args[i].substr(0, eq), defaults);
        if (!problem.empty()) problems.push_back(problem);
    }
    if (i < args.size()) {  // flags after --, for every run of the program
        const std::string stem = fs::path(program).stem().string();
        const std::vector<std::string> flags(args.begin() + std::ptrdiff_t(i) + 1, args.end());
        for (const std::string& p : check_program_args(stem, flags)) problems.push_back(p);
    }
    return problems;
}

bool is_make_option_with_value(const std::string& w) {
    return w == "-C" || w == "-f" || w == "-I" || w == "-o" || w == "-W" || w == "-l" || w == "--directory" || w == "--file";
}

// Problems with one command line; none when it is not one of the commands checked.
std::vector<std::string> check_command(const std::string& line, const fs::path& root, const std::set<std::string>& targets) {
    std::vector<std::string> problems;
    for (const std::vector<std::string>& words : simple_commands(line)) {
        std::size_t k = 0;
        while (k < words.size() && is_assignment(words[k])) ++k;  // SEEDS="1 2 3" tutorial/experiment.sh ...
        if (k >= words.size()) continue;
        const std::string& head = words[k];
        const std::vector<std::string> args(words.begin() + std::ptrdiff_t(k) + 1, words.end());
        if (head == "make") {
            for (std::size_t i = 0; i < args.size(); ++i) {
                if (is_make_option_with_value(args[i]) ||
                    (args[i] == "-j" && i + 1 < args.size() && std::all_of(args[i + 1].begin(), args[i + 1].end(), [](char c) { return c >= '0' && c <= '9'; }))) { ++i; continue; }
                if (starts_with(args[i], "-") || is_assignment(args[i])) continue;
                if (!targets.count(args[i]))
                    problems.push_back("the Makefile has no target '" + args[i] + "' (it has: " + joined(targets) + ")");
            }
        } else if (starts_with(head, "./ppo_")) {
            for (const std::string& p : check_program_args(head.substr(2), args)) problems.push_back(p);
        } else if (head == "tutorial/experiment.sh" || head == "./tutorial/experiment.sh") {
            for (const std::string& p : check_experiment(args, root)) problems.push_back(p);
        }
    }
    return problems;
}

bool is_checked_command(const std::string& text) {
    std::string t = trim(text);
    if (starts_with(t, "$ ")) t = trim(t.substr(2));
    // Leading assignments (SEEDS="1 2 3" ...) are allowed before the command.
    const std::vector<std::vector<std::string>> commands = simple_commands(t);
    if (commands.empty()) return false;
    for (const auto& words : commands) {
        std::size_t k = 0;
        while (k < words.size() && is_assignment(words[k])) ++k;
        if (k >= words.size()) continue;
        const std::string& head = words[k];
        if (head == "make" || starts_with(head, "./ppo_") || head == "tutorial/experiment.sh" || head == "./tutorial/experiment.sh")
            return true;
    }
    return false;
}

// Every checked command of a markdown file: lines of shell blocks, `$ ` lines of console blocks,
// and inline code spans that start with one of the checked commands.
struct Command {
    int line;
    std::string text, chapter, section;
};

std::vector<Command> commands_of(const Markdown& md) {
    std::vector<Command> out;
    for (const Block& b : md.blocks) {
        if (!b.file.empty()) continue;  // a quote of a project file, not instructions
        const bool console = b.language == "console";
        const bool shell = b.language == "sh" || b.language == "bash" || b.language == "shell" || b.language.empty();
        if (!console && !shell) continue;
        std::string pending;
        int pending_line = 0;
        for (std::size_t i = 0; i < b.content.size(); ++i) {
            std::string text = b.content[i];
            if (console) {
                if (!starts_with(text, "$ ") && pending.empty()) continue;
                if (pending.empty()) text = text.substr(2);
            } else if (starts_with(text, "$ ") && pending.empty()) {
                text = text.substr(2);
            }
            if (pending.empty()) pending_line = b.line + 1 + int(i);
            if (!text.empty() && text.back() == '\\') { pending += text.substr(0, text.size() - 1) + " "; continue; }
            pending += text;
            // Untagged blocks often hold output or flag lists: only what starts like a command counts.
            if (is_checked_command(pending)) out.push_back({pending_line, trim(pending), b.chapter, b.section});
            pending.clear();
        }
    }
    for (const Span& s : md.spans) {
        const std::string t = trim(s.text);
        if (t == "make" || starts_with(t, "make ") || starts_with(t, "./ppo_") || starts_with(t, "tutorial/experiment.sh") ||
            starts_with(t, "./tutorial/experiment.sh") || (is_checked_command(t) && is_assignment(t.substr(0, t.find(' ')))))
            out.push_back({s.line, t, s.chapter, s.section});
    }
    return out;
}

// ---- the checks, as functions of the markdown's text (so the checker itself can be tested) -----------

std::vector<std::string> quote_problems(const std::vector<std::string>& lines, const std::string& md_name, const fs::path& root) {
    const Markdown md = parse_markdown(lines);
    std::vector<std::string> problems;
    for (const std::string& p : md.problems) problems.push_back(md_name + ":" + p);
    for (const Block& b : md.blocks) {
        if (b.file.empty()) continue;
        for (const std::string& p : check_quote(b, md_name, root)) problems.push_back(p);
    }
    return problems;
}

std::vector<std::string> command_problems(const std::vector<std::string>& lines, const std::string& md_name, const fs::path& root) {
    const Markdown md = parse_markdown(lines);
    const std::set<std::string> targets = makefile_targets(root / "Makefile");
    std::vector<std::string> problems;
    for (const Command& c : commands_of(md))
        for (const std::string& p : check_command(c.text, root, targets))
            problems.push_back(where(md_name, c.line, c.chapter, c.section) + ": `" + c.text + "`: " + p);
    return problems;
}

std::vector<std::string> split_lines(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

// ---- the markdown files --------------------------------------------------------------------------------

struct MarkdownCase {
    std::string path;
    std::string name;     // as reported: relative to the project when inside it
    std::string test_id;  // the test case's name: `name`, made an identifier
};

void PrintTo(const MarkdownCase& c, std::ostream* os) { *os << c.name; }

std::vector<MarkdownCase> collect_markdown() {
    const fs::path root = PPO_SOURCE_DIR;
    std::vector<fs::path> files;
    if (fs::is_directory(root / "tutorial"))
        for (const auto& entry : fs::directory_iterator(root / "tutorial"))
            if (entry.is_regular_file() && entry.path().extension() == ".md") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    if (fs::is_regular_file(root / "README.md")) files.insert(files.begin(), root / "README.md");
    std::vector<MarkdownCase> cases;
    auto add = [&](const fs::path& p, const std::string& name, std::string id) {
        for (char& c : id) if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
        cases.push_back({p.string(), name, id});
    };
    for (const fs::path& p : files) add(p, fs::relative(p, root).string(), fs::relative(p, root).string());
    if (const char* extra = std::getenv("PPO_EXTRA_MARKDOWN")) {
        std::vector<fs::path> more;
        if (fs::is_directory(extra)) {
            for (const auto& entry : fs::directory_iterator(extra))
                if (entry.is_regular_file() && entry.path().extension() == ".md") more.push_back(entry.path());
        } else {
            more.push_back(extra);  // a missing file fails its case, rather than checking nothing
        }
        std::sort(more.begin(), more.end());
        for (const fs::path& p : more) add(p, p.string(), "extra_" + p.filename().string());
    }
    return cases;
}

std::string case_name(const ::testing::TestParamInfo<MarkdownCase>& info) { return info.param.test_id; }

class TutorialDocs : public ::testing::TestWithParam<MarkdownCase> {};

TEST_P(TutorialDocs, QuotedCodeIsVerbatim) {
    ASSERT_TRUE(fs::is_regular_file(GetParam().path)) << GetParam().path << " is not a file";
    const std::vector<std::string> lines = read_lines(GetParam().path);
    for (const std::string& p : quote_problems(lines, GetParam().name, PPO_SOURCE_DIR)) ADD_FAILURE() << p;
}

TEST_P(TutorialDocs, CommandsExist) {
    ASSERT_TRUE(fs::is_regular_file(GetParam().path)) << GetParam().path << " is not a file";
    const std::vector<std::string> lines = read_lines(GetParam().path);
    for (const std::string& p : command_problems(lines, GetParam().name, PPO_SOURCE_DIR)) ADD_FAILURE() << p;
}

INSTANTIATE_TEST_SUITE_P(Markdown, TutorialDocs, ::testing::ValuesIn(collect_markdown()), case_name);

// The tutorial is there: its index and the nine chapters, 00 to 08.
TEST(TutorialFiles, IndexAndChaptersExist) {
    const fs::path dir = fs::path(PPO_SOURCE_DIR) / "tutorial";
    EXPECT_TRUE(fs::is_regular_file(dir / "README.md"));
    for (int chapter = 0; chapter <= 8; ++chapter) {
        const std::string prefix = "0" + std::to_string(chapter) + "-";
        bool found = false;
        if (fs::is_directory(dir))
            for (const auto& entry : fs::directory_iterator(dir))
                found = found || (starts_with(entry.path().filename().string(), prefix) && entry.path().extension() == ".md");
        EXPECT_TRUE(found) << "no tutorial/" << prefix << "*.md";
    }
}

// ---- the Makefile's list of targets, and README.md's table of the tests ------------------------------

// `make help` prints the Makefile's head comment: every target declared .PHONY must be on it (as
// "make NAME"), and every name on it must be a target.
TEST(TutorialFiles, MakeHelpListsEveryPhonyTarget) {
    const fs::path root = PPO_SOURCE_DIR;
    std::set<std::string> phony;
    for (const std::string& line : read_lines(root / "Makefile"))
        if (starts_with(line, ".PHONY:")) {
            std::istringstream names(line.substr(7));
            for (std::string name; names >> name;) phony.insert(name);
        }
    ASSERT_FALSE(phony.empty()) << "no .PHONY line in the Makefile";
    // MAKEFLAGS emptied: run by `make test`, ctest has make's own (its jobserver) in its environment.
    const RunResult help = run("MAKEFLAGS= MAKELEVEL= make --no-print-directory -s -C " + shell_quote(root.string()) + " help");
    ASSERT_EQ(help.status, 0) << help.output;
    std::set<std::string> listed;
    for (const std::string& line : markdown::split_lines(help.output)) {
        std::istringstream words(line);
        std::string first, name;
        if (words >> first >> name && first == "make") listed.insert(name);
    }
    for (const std::string& name : phony) EXPECT_EQ(listed.count(name), 1u) << "make help does not list " << name << ":\n" << help.output;
    const std::set<std::string> targets = makefile_targets(root / "Makefile");
    for (const std::string& name : listed) EXPECT_EQ(targets.count(name), 1u) << "make help lists " << name << ", which is no target";
}

// A test's name, as --gtest_filter and ctest -R see it ("Suite.Name", "Prefix/Suite.Name/Case"),
// and the file that defines it.
struct RegisteredTest {
    std::string name, file;
};

std::vector<RegisteredTest> registered_tests() {
    std::vector<RegisteredTest> all;
    const testing::UnitTest& unit = *testing::UnitTest::GetInstance();
    for (int i = 0; i < unit.total_test_suite_count(); ++i) {
        const testing::TestSuite& suite = *unit.GetTestSuite(i);
        for (int j = 0; j < suite.total_test_count(); ++j) {
            const testing::TestInfo& t = *suite.GetTestInfo(j);
            all.push_back({std::string(t.test_suite_name()) + "." + t.name(), fs::path(t.file()).filename().string()});
        }
    }
    return all;
}

// GoogleTest's filter: patterns separated by ':', with * and ?; those after a '-' exclude.
bool glob_match(const char* pattern, const char* s) {
    if (*pattern == '\0') return *s == '\0';
    if (*pattern == '*') return glob_match(pattern + 1, s) || (*s != '\0' && glob_match(pattern, s + 1));
    return *s != '\0' && (*pattern == '?' || *pattern == *s) && glob_match(pattern + 1, s + 1);
}

bool matches_filter(const std::string& name, const std::string& filter) {
    auto any = [&name](const std::string& patterns) {
        std::istringstream in(patterns);
        for (std::string p; std::getline(in, p, ':');)
            if (glob_match(p.c_str(), name.c_str())) return true;
        return false;
    };
    const std::size_t dash = filter.find('-');
    const std::string positive = filter.substr(0, dash);
    return (positive.empty() || any(positive)) && (dash == std::string::npos || !any(filter.substr(dash + 1)));
}

// README.md's table of the test files: each row's --gtest_filter runs exactly the tests its file
// defines, and every tests/*_test.cpp has a row. Every other `--gtest_filter='F'` and `ctest -R 'R'`
// the README prints runs at least one test: a filter that matches nothing runs nothing and still
// prints PASSED.
TEST(TutorialFiles, ReadmeTestCommandsRunTheTestsTheyName) {
    const fs::path root = PPO_SOURCE_DIR;
    const std::vector<RegisteredTest> tests = registered_tests();
    std::set<std::string> ctest_names;  // ctest's: these, and the programs CMakeLists.txt adds as tests
    for (const RegisteredTest& t : tests) ctest_names.insert(t.name);
    static const std::regex add_test(R"(add_test\(NAME ([^ )]+))"), variable(R"(\$\{[^}]*\})");
    for (const std::string& line : read_lines(root / "CMakeLists.txt")) {
        std::smatch m;
        if (std::regex_search(line, m, add_test)) ctest_names.insert(std::regex_replace(m[1].str(), variable, "1"));
    }
    static const std::regex row(R"(^\| `tests/([a-z_]+_test\.cpp)` \|.*--gtest_filter='([^']*)')");
    static const std::regex filter(R"(--gtest_filter='([^']*)')"), ctest(R"(ctest [^`]*-R '([^']*)')");
    std::set<std::string> rows;
    int filters = 0, regexes = 0;
    for (const std::string& line : read_lines(root / "README.md")) {
        std::smatch m;
        if (std::regex_search(line, m, row)) {
            rows.insert(m[1]);
            for (const RegisteredTest& t : tests)
                EXPECT_EQ(matches_filter(t.name, m[2]), t.file == m[1].str())
                    << "README.md's row of tests/" << m[1] << ", filter '" << m[2] << "', and " << t.name << " (in " << t.file << ")";
        }
        for (auto f = std::sregex_iterator(line.begin(), line.end(), filter); f != std::sregex_iterator(); ++f, ++filters) {
            const std::string pattern = (*f)[1];
            EXPECT_TRUE(std::any_of(tests.begin(), tests.end(), [&](const RegisteredTest& t) { return matches_filter(t.name, pattern); }))
                << "README.md: --gtest_filter='" << pattern << "' runs no test";
        }
        for (auto r = std::sregex_iterator(line.begin(), line.end(), ctest); r != std::sregex_iterator(); ++r, ++regexes) {
            const std::regex re((*r)[1].str());
            EXPECT_TRUE(std::any_of(ctest_names.begin(), ctest_names.end(), [&](const std::string& n) { return std::regex_search(n, re); }))
                << "README.md: ctest -R '" << (*r)[1] << "' runs no test";
        }
    }
    EXPECT_GT(filters, 0);
    EXPECT_GT(regexes, 0);
    for (const auto& entry : fs::directory_iterator(root / "tests")) {
        const std::string name = entry.path().filename().string();
        if (name.size() > 9 && name.compare(name.size() - 9, 9, "_test.cpp") == 0) {
            EXPECT_EQ(rows.count(name), 1u) << "README.md's table of the tests has no row for tests/" << name;
        }
    }
}

// ---- the checker bites: it must fail on what it exists to catch ---------------------------------------------

// Three consecutive lines of a project file, from the middle of it.
std::vector<std::string> some_lines(const std::string& file, const std::string& containing) {
    const std::vector<std::string> source = read_lines(fs::path(PPO_SOURCE_DIR) / file);
    for (std::size_t i = 0; i + 2 < source.size(); ++i)
        if (source[i].find(containing) != std::string::npos) return {source[i], source[i + 1], source[i + 2]};
    return {};
}

std::vector<std::string> block(const std::string& fence_info, const std::vector<std::string>& content) {
    std::vector<std::string> lines{"# Chapter", "## Section", "", "```" + fence_info};
    lines.insert(lines.end(), content.begin(), content.end());
    lines.push_back("```");
    return lines;
}

TEST(TutorialChecker, AVerbatimQuotePasses) {
    const std::vector<std::string> quote = some_lines("ppo.hpp", "inline Var operator+(Var a, Var b)");
    ASSERT_EQ(quote.size(), 3u);
    EXPECT_TRUE(quote_problems(block("cpp file=ppo.hpp", quote), "scratch.md", PPO_SOURCE_DIR).empty());
}

TEST(TutorialChecker, AnAlteredLineIsReportedWithItsChapter) {
    std::vector<std::string> quote = some_lines("ppo.hpp", "inline Var operator+(Var a, Var b)");
    ASSERT_EQ(quote.size(), 3u);
    quote[1] += " // changed";
    const std::vector<std::string> problems = quote_problems(block("cpp file=ppo.hpp", quote), "scratch.md", PPO_SOURCE_DIR);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("scratch.md:4 (chapter \"Chapter\", section \"Section\")"), std::string::npos) << problems[0];
    EXPECT_NE(problems[0].find("Its line 2 (markdown line 6)"), std::string::npos) << problems[0];
    EXPECT_NE(problems[0].find(quote[1]), std::string::npos) << problems[0];
}

TEST(TutorialChecker, ReindentedLinesAndWrongFilesAreCaught) {
    std::vector<std::string> quote = some_lines("ppo.hpp", "inline Var operator+(Var a, Var b)");
    ASSERT_EQ(quote.size(), 3u);
    std::vector<std::string> indented = quote;
    indented[0] = "    " + indented[0];
    const std::vector<std::string> p1 = quote_problems(block("cpp file=ppo.hpp", indented), "scratch.md", PPO_SOURCE_DIR);
    ASSERT_EQ(p1.size(), 1u);
    EXPECT_NE(p1[0].find("other indentation"), std::string::npos) << p1[0];
    EXPECT_EQ(quote_problems(block("cpp file=ppo_cartpole.cpp", quote), "scratch.md", PPO_SOURCE_DIR).size(), 1u);
    EXPECT_EQ(quote_problems(block("cpp file=no_such_file.hpp", quote), "scratch.md", PPO_SOURCE_DIR).size(), 1u);
    // A block without file= is not a quote, and an unclosed fence is reported.
    EXPECT_TRUE(quote_problems(block("cpp", {"int made_up();"}), "scratch.md", PPO_SOURCE_DIR).empty());
    EXPECT_EQ(quote_problems({"```cpp file=ppo.hpp", quote[0]}, "scratch.md", PPO_SOURCE_DIR).size(), 1u);
}

TEST(TutorialChecker, CommandsThatDoNotExistAreCaught) {
    auto problems = [](const std::vector<std::string>& lines) { return command_problems(lines, "scratch.md", PPO_SOURCE_DIR); };
    // Ones that exist.
    EXPECT_TRUE(problems({"```sh", "make run", "make test && make figures", "./ppo_cartpole --seed 3 --steps 20000 --quiet", "```"}).empty());
    EXPECT_TRUE(problems({"```console", "$ ./ppo_pendulum --preset rltools --quiet | tail -n 1", "result env=... (output)", "```"}).empty());
    EXPECT_TRUE(problems({"```sh", "./ppo_cartpole --preset cleanrl --seed 2 --quiet", "./ppo_pendulum --preset cleanrl", "```"}).empty());
    EXPECT_TRUE(problems({"```console check", "$ ./ppo_cartpole --quiet --stats /tmp/s.csv", "result env=CartPole-v1 train_seconds=…", "```"}).empty());  // make check-numbers' blocks
    EXPECT_TRUE(problems({"Run `tutorial/experiment.sh ppo_cartpole.cpp clip_range=0.02 -- --steps 100000` and `make bench`."}).empty());
    EXPECT_TRUE(problems({"```sh", "SEEDS=\"1 2 3\" tutorial/experiment.sh ppo_pendulum.cpp normalize_observations=false", "```"}).empty());
    // Ones that do not.
    EXPECT_EQ(problems({"```sh", "make benchmark", "```"}).size(), 1u);
    EXPECT_EQ(problems({"Then `make run-cartpole`."}).size(), 1u);
    EXPECT_EQ(problems({"```sh", "./ppo_cartpole --episodes 10", "```"}).size(), 1u);
    EXPECT_EQ(problems({"```console check", "$ ./ppo_cartpole --episodes 10", "result ...", "```"}).size(), 1u);
    EXPECT_EQ(problems({"```sh", "./ppo_cartpole --preset rltools", "```"}).size(), 1u);  // rltools is only ppo_pendulum's
    EXPECT_EQ(problems({"```sh", "./ppo_pendulum --preset fast", "```"}).size(), 1u);
    EXPECT_EQ(problems({"```sh", "./ppo_cartpole --seed abc", "```"}).size(), 1u);       // the program's own parser refuses it
    EXPECT_EQ(problems({"```sh", "./ppo_lunarlander", "```"}).size(), 1u);
    EXPECT_EQ(problems({"`tutorial/experiment.sh ppo_cartpole.cpp clip=0.1`"}).size(), 1u);
    EXPECT_EQ(problems({"`tutorial/experiment.sh ppo_lunar.cpp clip_range=0.1`"}).size(), 1u);
    EXPECT_EQ(problems({"`tutorial/experiment.sh ppo_cartpole.cpp clip_range=0.1 -- --bogus`"}).size(), 1u);
    // Not checked: other commands, and output lines of a console block.
    EXPECT_TRUE(problems({"```console", "$ cmake --build build-tut", "make: *** No rule to make target", "```"}).empty());
    const std::vector<std::string> p = problems({"# Chapter", "text", "```sh", "make benchmark", "```"});
    ASSERT_EQ(p.size(), 1u);
    EXPECT_NE(p[0].find("scratch.md:4 (chapter \"Chapter\")"), std::string::npos) << p[0];
    EXPECT_NE(p[0].find("`make benchmark`: the Makefile has no target 'benchmark'"), std::string::npos) << p[0];
}

TEST(TutorialChecker, ConstantsExperimentShCannotChangeAreCaught) {
    const std::vector<std::string> source = split_lines(
        "struct Config {\n"
        "    static constexpr double clip_range = 0.2;  // epsilon\n"
        "    static constexpr double obs_clip = 10.0, reward_clip = 10.0;\n"
        "};\n"
        "struct Preset {\n"
        "    static constexpr int preset_only = 3;\n"
        "};\n");
    const std::vector<std::string> defaults = split_lines(
        "struct Defaults {\n"
        "    static constexpr double gamma = 0.99;  // discount\n"
        "    static constexpr int num_envs = 1, num_steps = 2048;\n"
        "};\n"
        "struct Other {\n"
        "    static constexpr int not_a_default = 1;\n"
        "};\n");
    EXPECT_EQ(check_constant(source, "p.cpp", "clip_range", defaults), "");
    EXPECT_EQ(check_constant(source, "p.cpp", "gamma", defaults), "");      // inherited: experiment.sh adds it
    EXPECT_EQ(check_constant(source, "p.cpp", "num_steps", defaults), "");  // the second on its line
    EXPECT_NE(check_constant(source, "p.cpp", "obs_clip", defaults).find("shares"), std::string::npos);
    EXPECT_NE(check_constant(source, "p.cpp", "preset_only", defaults).find("after the first configuration struct"), std::string::npos);
    EXPECT_NE(check_constant(source, "p.cpp", "missing", defaults).find("no `static constexpr"), std::string::npos);
    EXPECT_NE(check_constant(source, "p.cpp", "not_a_default", defaults).find("no `static constexpr"), std::string::npos);
}

}  // namespace
