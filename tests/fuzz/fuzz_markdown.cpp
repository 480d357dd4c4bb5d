// A fuzz target for make check-numbers' reader of markdown (tests/markdown.hpp, and the check
// blocks tests/check_numbers.cpp finds in it) and its line comparison: any bytes at all must be
// read with no crash, no hang and no undefined behaviour (a long line once overflowed the stack),
// every check found must lie inside the file, and a line must match itself.
//
//   make fuzz                        libFuzzer (clang++), FUZZ_SECONDS per target, from the corpus
//   build/fuzz_markdown DIR          replays every file in DIR (CTest does this with the corpus)
//
// tests/fuzz/corpus/markdown/ holds pieces of the tutorial's chapters and broken fences.
#define CHECK_NUMBERS_NO_MAIN
#include "tests/check_numbers.cpp"

#include <cstdint>
#include <cstdlib>

namespace {
bool repeats_a_key(const std::string& line) {
    const auto kv = keys_of(line);
    for (std::size_t i = 0; i < kv.size(); ++i)
        for (std::size_t j = i + 1; j < kv.size(); ++j)
            if (kv[i].first == kv[j].first) return true;
    return false;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    std::vector<std::string> problems;
    const std::vector<Check> checks = checks_in(text, "fuzz.md", problems);
    const int lines = int(split_lines(text).size());
    for (const Check& c : checks) {
        if (c.line < 1 || c.line > lines || c.block < 1 || c.block >= c.line) std::abort();
        for (const Expected& e : c.expected) {
            if (e.line <= c.line || e.line > lines) std::abort();
            // A quote matches itself (but for a result line that repeats a key, which no program
            // prints: its keys are compared by name).
            if (!same_line(e.text, e.text) && !(is_result(e.text) && repeats_a_key(e.text))) std::abort();
            (void)same_shape(e.text, e.text);
        }
    }
    // The comparison of a whole check against an output made of its own quoted lines, and of the
    // input's own halves, whatever they hold.
    for (const Check& c : checks) {
        Measured m;
        m.status = 0;
        for (const Expected& e : c.expected) m.lines.push_back(e.text);
        (void)compare(c, m);
    }
    (void)same_line(text.substr(0, size / 2), text.substr(size / 2));
    (void)&run;        // the checker's own: never run commands from the fuzzer
    (void)&checks_of;  // (which reads a file: checks_in, above, is its reader)
    return 0;
}

#include "replay_main.hpp"  // without libFuzzer: a main() that replays files
