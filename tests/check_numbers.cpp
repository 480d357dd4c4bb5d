// make check-numbers: every figure the README and the tutorial quote from a run, run again and compared.
//
// usage: tests/check_numbers [-j JOBS] FILE.md...   (from the project's top folder; `make check-numbers`
//        runs it with -j 2: two blocks at a time)
//
// A quoted run is a fenced block whose info string is `console check`:
//
//     ```console check
//     $ ./ppo_cartpole --quiet
//     result env=CartPole-v1 seed=1 env_steps=30720 updates=60 train_seconds=0.16 solved=1 ...
//     ```
//
// Each `$ COMMAND` line (a trailing `\` continues it on the next line) is run with `sh -c` from the
// project's top folder, stdin from /dev/null, stdout and stderr together; the lines under it, up to
// the next `$ ` line or the end of the block, are its expected output. A command with no lines under
// it is run (later commands may read what it writes) but its output is not compared. A command that
// exits non-zero is a mismatch. A block's commands run in their order; blocks run in the order of the
// files, JOBS at a time (so a command that reads a file another command writes must follow that
// command in the same block, and name a file no other block writes). An identical command string is
// run once and its output reused; a block that repeats a command another block runs waits for it,
// which is how a block says that it reads that command's files.
//
// How a quoted line is compared with the measured one:
//  - `result ...` lines key by key: every key of the measured line but the timings must be in the
//    quoted line with the same value, and the quoted line must have no key the measured one lacks.
//    The timings are `train_seconds` and every key containing `_us_`: the quote may give them any
//    value (what it measured once, for the reader), write them as `train_seconds=…`, or omit them.
//  - every other line exactly (trailing blanks aside), except that wall-clock figures are masked on both sides: the number
//    after `steps/s`, a number followed by ` s`, ` ms` or ` us` (seconds, milliseconds,
//    microseconds), and a number followed by ` GFLOP/s`. A `…` in a quoted line also matches any run
//    of non-blank characters (for other figures that are not the program's to decide).
//  - a line that is only `...` or `…` stands for any number of measured lines (an excerpt); without
//    one the quoted lines must be the whole output, line for line.
// A mismatch prints the markdown file and line, the command, the quoted and the measured line (and,
// for result lines, each key that differs); all blocks are checked before the exit status (1 if any
// mismatch) is returned. The total wall time is printed at the end.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "markdown.hpp"

#include <sys/wait.h>  // WIFEXITED, WEXITSTATUS: pclose's status (POSIX, as popen)

namespace {

const std::string ellipsis = "\xE2\x80\xA6";  // …, UTF-8

using markdown::split_lines;
using markdown::starts_with;
using markdown::shell_quote;
using markdown::trim;

// ---- the check blocks of a markdown file ------------------------------------------------------------

struct Expected {
    int line;  // 1-based, in the markdown file
    std::string text;
};

struct Check {
    std::string file;
    int line;  // of the `$ ` line
    std::string command;
    std::vector<Expected> expected;
    int block = 0;  // the line of its block's opening fence: a block's commands run in order
};

// The checks of a markdown file's text (`path` names it in the problems).
std::vector<Check> checks_in(const std::string& text, const std::string& path, std::vector<std::string>& problems) {
    const std::vector<std::string> lines = split_lines(text);
    std::vector<Check> checks;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        markdown::Fence fence;
        if (!markdown::read_fence(lines, i, fence)) continue;
        if (!fence.closed) problems.push_back(path + ":" + std::to_string(fence.line) + ": the fence opened here is never closed");
        std::istringstream info(fence.info);
        std::string language, word;
        info >> language;
        bool check = false;
        while (info >> word) check = check || word == "check";
        if (!check || language != "console") continue;
        bool in_command = false;
        for (std::size_t k = 0; k < fence.content.size(); ++k) {
            std::string text = fence.content[k];
            const int line = fence.content_lines[k];
            if (in_command) {  // the continuation of a `\` line
                Check& c = checks.back();
                in_command = !text.empty() && text.back() == '\\';
                c.command += in_command ? text.substr(0, text.size() - 1) + " " : text;
            } else if (starts_with(text, "$ ")) {
                text = text.substr(2);
                in_command = !text.empty() && text.back() == '\\';
                checks.push_back({path, line, in_command ? text.substr(0, text.size() - 1) + " " : text, {}, fence.line});
            } else if (!checks.empty() && checks.back().line > fence.line) {
                checks.back().expected.push_back({line, text});
            } else if (!trim(text).empty()) {
                problems.push_back(path + ":" + std::to_string(line) + ": a `console check` block must start with a `$ ` command line");
            }
        }
    }
    for (Check& c : checks) c.command = trim(c.command);
    return checks;
}

// A folder would read as a file without checks (it passed), a FIFO would block the read: each is
// refused before it is opened.
std::vector<Check> checks_of(const std::string& path, std::vector<std::string>& problems) {
    std::error_code error;
    const auto status = std::filesystem::status(path, error);
    if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
        problems.push_back(path + ": not a regular file (a folder, a FIFO or a device)");
        return {};
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) { problems.push_back(path + ": cannot open"); return {}; }
    std::stringstream all;
    all << in.rdbuf();
    return checks_in(all.str(), path, problems);
}

// ---- running ---------------------------------------------------------------------------------------

struct Measured {
    int status = -1;
    std::string failure;  // when status is -1: why (it could not start, a signal ended it)
    std::vector<std::string> lines;
    double seconds = 0;
};

Measured run(const std::string& command) {
    Measured r;
    const auto start = std::chrono::steady_clock::now();
    std::FILE* pipe = popen(("sh -c " + shell_quote(command) + " 2>&1 < /dev/null").c_str(), "r");
    if (pipe) {
        std::string output;
        char buffer[4096];
        for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
        const int raw = pclose(pipe);
        r.status = (raw != -1 && WIFEXITED(raw)) ? WEXITSTATUS(raw) : -1;
        if (raw == -1) r.failure = std::string("its end could not be read: ") + std::strerror(errno);
        else if (WIFSIGNALED(raw)) r.failure = "signal " + std::to_string(WTERMSIG(raw)) + " (" + strsignal(WTERMSIG(raw)) + ") ended it";
        r.lines = split_lines(output);
    } else {
        r.failure = std::string("it could not be started: ") + std::strerror(errno);
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

// ---- comparing ---------------------------------------------------------------------------------------

bool is_result(const std::string& s) { return starts_with(s, "result "); }

bool is_timing_key(const std::string& key) { return key == "train_seconds" || key.find("_us_") != std::string::npos; }

std::vector<std::pair<std::string, std::string>> keys_of(const std::string& line) {
    std::vector<std::pair<std::string, std::string>> kv;
    std::istringstream words(line.substr(7));
    for (std::string w; words >> w;) {
        const std::size_t eq = w.find('=');
        kv.push_back(eq == std::string::npos ? std::make_pair(w, std::string()) : std::make_pair(w.substr(0, eq), w.substr(eq + 1)));
    }
    return kv;
}

// The keys of two result lines that differ, as "key: quoted A, measured B"; empty if they agree.
std::vector<std::string> result_differences(const std::string& quoted, const std::string& measured) {
    const auto q = keys_of(quoted), m = keys_of(measured);
    auto find = [](const std::vector<std::pair<std::string, std::string>>& kv, const std::string& key) -> const std::string* {
        for (const auto& p : kv) if (p.first == key) return &p.second;
        return nullptr;
    };
    std::vector<std::string> out;
    for (const auto& [key, value] : m) {
        if (is_timing_key(key)) continue;
        const std::string* qv = find(q, key);
        if (!qv) out.push_back(key + ": not quoted, measured " + value);
        else if (*qv != value) out.push_back(key + ": quoted " + *qv + ", measured " + value);
    }
    for (const auto& [key, value] : q)
        if (!find(m, key)) out.push_back(key + ": quoted " + value + ", not in the measured line");
    return out;
}

// Wall-clock figures replaced by … (on both sides of a comparison): the number after `steps/s`
// and its blanks, and a number followed by a blank and s, ms, us or GFLOP/s (then not a letter,
// digit or _). Written as plain scans, not std::regex, whose matcher recurses once per character
// and overflowed the stack on a line of 60,000 characters.
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_word(char c) { return is_digit(c) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
// The end of a number d+(.d+)? at i, or i if there is none.
std::size_t number_end(const std::string& s, std::size_t i) {
    std::size_t j = i;
    while (j < s.size() && is_digit(s[j])) ++j;
    if (j == i) return i;
    if (j + 1 < s.size() && s[j] == '.' && is_digit(s[j + 1])) {
        j += 2;
        while (j < s.size() && is_digit(s[j])) ++j;
    }
    return j;
}
std::string mask_timings(const std::string& s) {
    std::string out;
    std::size_t i = 0;
    while (i < s.size()) {
        if (s.compare(i, 7, "steps/s") == 0) {
            std::size_t j = i + 7;
            while (j < s.size() && s[j] == ' ') ++j;
            const std::size_t end = number_end(s, j);
            if (j > i + 7 && end > j) { out += "steps/s " + ellipsis; i = end; continue; }
        }
        const std::size_t end = number_end(s, i);
        bool masked = false;
        if (end > i && end < s.size() && s[end] == ' ')
            for (const std::string unit : {"s", "ms", "us", "GFLOP/s"}) {
                const std::size_t after = end + 1 + unit.size();
                if (s.compare(end + 1, unit.size(), unit) == 0 && (after == s.size() || !is_word(s[after]))) {
                    out += ellipsis + " " + unit;
                    i = after;
                    masked = true;
                    break;
                }
            }
        if (!masked) out += s[i++];
    }
    return out;
}

// `quoted` against `measured`, where … in `quoted` matches any run of non-blank characters. It
// follows the set of places in `measured` that the quote read so far can end at, one character
// (or …) of the quote at a time: no recursion, and time in proportion to the quote's length times
// that set's size, whatever the lines hold.
bool glob_match(const std::string& q, const std::string& m) {
    std::vector<std::size_t> at{0}, next;
    for (std::size_t qi = 0; qi < q.size() && !at.empty();) {
        next.clear();
        if (q.compare(qi, ellipsis.size(), ellipsis) == 0) {
            qi += ellipsis.size();
            for (std::size_t p : at) {  // p, then each place after one more non-blank character
                if (!next.empty() && p <= next.back()) continue;  // reached already, and all it reaches
                next.push_back(p);
                for (std::size_t e = p; e < m.size() && m[e] != ' ' && m[e] != '\t'; ++e) next.push_back(e + 1);
            }
        } else {
            for (std::size_t p : at)
                if (p < m.size() && m[p] == q[qi]) next.push_back(p + 1);
            ++qi;
        }
        at.swap(next);
    }
    return !at.empty() && at.back() == m.size();
}

bool same_line(const std::string& quoted_line, const std::string& measured_line) {
    // Trailing blanks aside (editors strip them from markdown).
    const std::string quoted = quoted_line.substr(0, quoted_line.find_last_not_of(" \t") + 1);
    const std::string measured = measured_line.substr(0, measured_line.find_last_not_of(" \t") + 1);
    if (is_result(quoted) && is_result(measured)) return result_differences(quoted, measured).empty();
    if (is_result(quoted) != is_result(measured)) return false;
    return glob_match(mask_timings(quoted), mask_timings(measured));
}

// The same kind of line, figures aside: the text with digits and signs removed is the same.
bool same_shape(const std::string& quoted, const std::string& measured) {
    if (is_result(quoted) || is_result(measured)) return is_result(quoted) && is_result(measured);
    auto shape = [](const std::string& s) {
        std::string out;
        for (char c : mask_timings(s))
            if (!(c >= '0' && c <= '9') && c != '.' && c != '-' && c != '+' && c != ' ') out += c;
        return out;
    };
    return shape(quoted) == shape(measured);
}

bool is_gap(const std::string& s) { return trim(s) == "..." || trim(s) == ellipsis; }

// Every mismatch of a check against its measured output, each a few lines of text. The quoted lines
// are cut at the gaps (`...`) into runs. The first run, unless a gap precedes it, is compared with the
// output's first lines; the last, unless a gap follows it, with its last lines; a run between two gaps
// with the first place in the output where it matches whole (else where its first line's kind of
// line first appears), at or after the end of the run before it.
std::vector<std::string> compare(const Check& c, const Measured& m) {
    std::vector<std::string> out;
    const std::string head = "`" + c.command + "`";
    auto report = [&](const Expected& e, const std::string& measured) {
        std::string s = c.file + ":" + std::to_string(e.line) + ": " + head + "\n    quoted:   " + e.text + "\n    measured: " + measured;
        if (is_result(e.text) && is_result(measured))
            for (const std::string& d : result_differences(e.text, measured)) s += "\n      " + d;
        out.push_back(s);
    };
    if (m.status != 0)
        out.push_back(c.file + ":" + std::to_string(c.line) + ": " + head +
                      (m.status == -1 ? " failed: " + (m.failure.empty() ? std::string("for no reason given") : m.failure)
                       : m.status > 128 && m.status < 128 + 65
                           ? " exited with status " + std::to_string(m.status) + " (the shell's way of saying: signal " +
                                 std::to_string(m.status - 128) + ", " + strsignal(m.status - 128) + ", ended the command)"
                           : " exited with status " + std::to_string(m.status)) +
                      (m.lines.empty() ? "" : "; its last line: " + m.lines.back()));
    if (c.expected.empty()) return out;
    struct Run { std::vector<Expected> lines; bool gap_before = false, gap_after = false; };
    std::vector<Run> runs(1);
    for (const Expected& e : c.expected) {
        if (!is_gap(e.text)) { runs.back().lines.push_back(e); continue; }
        runs.back().gap_after = true;
        runs.emplace_back();
        runs.back().gap_before = true;
    }
    const std::vector<std::string>& ml = m.lines;
    auto matches_at = [&](const Run& r, std::size_t at) {
        if (at + r.lines.size() > ml.size()) return false;
        for (std::size_t k = 0; k < r.lines.size(); ++k)
            if (!same_line(r.lines[k].text, ml[at + k])) return false;
        return true;
    };
    std::size_t pos = 0;
    for (const Run& r : runs) {
        if (r.lines.empty()) continue;
        std::size_t at = pos;
        if (r.gap_before && !r.gap_after) {
            at = ml.size() >= r.lines.size() ? std::max(pos, ml.size() - r.lines.size()) : pos;
        } else if (r.gap_before) {
            std::size_t j = pos;
            while (j < ml.size() && !matches_at(r, j)) ++j;
            if (j == ml.size()) {
                j = pos;
                while (j < ml.size() && !same_shape(r.lines[0].text, ml[j])) ++j;
            }
            at = j;
        }
        for (std::size_t k = 0; k < r.lines.size(); ++k) {
            if (at + k >= ml.size()) report(r.lines[k], "(the output has ended)");
            else if (!same_line(r.lines[k].text, ml[at + k])) report(r.lines[k], ml[at + k]);
        }
        pos = std::min(ml.size(), at + r.lines.size());
    }
    if (!runs.back().gap_before && pos < ml.size())
        out.push_back(c.file + ":" + std::to_string(c.expected.back().line) + ": " + head + ": the output goes on for " +
                      std::to_string(ml.size() - pos) + " more line(s) than quoted, the first:\n    measured: " + ml[pos]);
    return out;
}

}  // namespace

#ifndef CHECK_NUMBERS_NO_MAIN  // tests/fuzz/fuzz_markdown.cpp includes this file for its reader
int main(int argc, char** argv) {
    const auto start = std::chrono::steady_clock::now();
    // A command such as `make run` must not think it is a sub-make of `make check-numbers`.
    unsetenv("MAKEFLAGS");
    unsetenv("MFLAGS");
    unsetenv("MAKELEVEL");
    int jobs = 1, first_file = 1;
    if (argc > 2 && std::string(argv[1]) == "-j") {
        char* end = nullptr;
        const long asked = std::strtol(argv[2], &end, 10);  // atoi would take 4294967297 for 1 and 2x for 2
        jobs = end != argv[2] && *end == '\0' && asked >= 1 && asked <= 64 ? int(asked) : 0;
        first_file = 3;
        if (jobs < 1) { std::fprintf(stderr, "check_numbers: -j needs a number of jobs from 1 to 64, not '%s'\n", argv[2]); return 2; }
    }
    if (first_file >= argc) {  // nothing to check is not a pass
        std::fprintf(stderr, "usage: check_numbers [-j JOBS] FILE.md...\n");
        return 2;
    }
    std::vector<std::string> problems;
    std::vector<Check> checks;
    for (int i = first_file; i < argc; ++i)
        for (Check& c : checks_of(argv[i], problems)) checks.push_back(std::move(c));
    // The blocks are independent (a command may read only what an earlier command of its own block
    // wrote), so `-j N` runs N blocks at a time; within a block the commands run in order. An
    // identical command string runs once: a block that needs one already running waits for it.
    std::vector<std::vector<std::size_t>> blocks;  // indices into checks
    for (std::size_t k = 0; k < checks.size(); ++k) {
        if (k == 0 || checks[k].file != checks[k - 1].file || checks[k].block != checks[k - 1].block) blocks.emplace_back();
        blocks.back().push_back(k);
    }
    struct Entry { bool done = false; Measured measured; };
    std::map<std::string, Entry> cache;
    std::mutex mutex;
    std::condition_variable finished;
    std::size_t next_block = 0;
    int runs = 0;
    auto measure = [&](const Check& c) -> const Measured& {
        std::unique_lock<std::mutex> lock(mutex);
        auto [it, is_new] = cache.try_emplace(c.command);
        if (!is_new) {
            finished.wait(lock, [&] { return it->second.done; });
            return it->second.measured;
        }
        ++runs;
        lock.unlock();
        Measured m = run(c.command);
        lock.lock();
        std::printf("%s:%d: $ %s   (%.1f s)\n", c.file.c_str(), c.line, c.command.c_str(), m.seconds);
        std::fflush(stdout);
        it->second.measured = std::move(m);
        it->second.done = true;
        finished.notify_all();
        return it->second.measured;
    };
    std::vector<std::vector<std::string>> mismatches_of(checks.size());
    auto worker = [&] {
        for (;;) {
            std::size_t b;
            {
                std::lock_guard<std::mutex> lock(mutex);
                if (next_block == blocks.size()) return;
                b = next_block++;
            }
            for (std::size_t k : blocks[b]) mismatches_of[k] = compare(checks[k], measure(checks[k]));
        }
    };
    std::vector<std::thread> workers;
    for (int j = 0; j < jobs; ++j) workers.emplace_back(worker);
    for (std::thread& w : workers) w.join();

    int mismatches = 0;
    std::vector<std::string> failed;  // each mismatch's first line, listed again at the end
    for (std::size_t k = 0; k < checks.size(); ++k)
        for (const std::string& p : mismatches_of[k]) {
            std::cout << "MISMATCH " << p << "\n";
            failed.push_back(p.substr(0, p.find('\n')));
            ++mismatches;
        }
    for (const std::string& p : problems) std::cout << "PROBLEM " << p << "\n";
    if (!failed.empty()) {
        std::cout << "\nThe mismatches, again:\n";
        for (const std::string& f : failed) std::cout << "  " << f << "\n";
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("check-numbers: %zu quoted commands in %d file(s), %d run (the rest identical to one before), "
                "%d mismatch(es), %zu problem(s); %.1f s wall time\n",
                checks.size(), argc - first_file, runs, mismatches, problems.size(), seconds);
    return (mismatches || !problems.empty()) ? 1 : 0;
}
#endif
