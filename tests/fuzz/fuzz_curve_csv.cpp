// A fuzz target for examples/seed_band's reader of training curves (examples/curve_csv.hpp): any
// bytes at all must be read or refused with a reason, with no crash, no hang and no undefined
// behaviour, and what is accepted must be what seed_band may use.
//
//   make fuzz                        libFuzzer (clang++), FUZZ_SECONDS per target, from the corpus
//   build/fuzz_curve_csv DIR         replays every file in DIR (CTest does this with the corpus)
//
// tests/fuzz/corpus/curve_csv/ holds real curves (`--csv`) and broken ones.
#include "examples/curve_csv.hpp"

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::string error;
    const std::vector<Episode> episodes = parse_curve(std::string(reinterpret_cast<const char*>(data), size), "fuzz.csv", error);
    if (!error.empty()) {
        if (!episodes.empty() || error.rfind("fuzz.csv:", 0) != 0) std::abort();  // refused: nothing, and the file named
        return 0;
    }
    if (episodes.empty()) std::abort();  // accepted: at least one episode,
    for (std::size_t i = 0; i < episodes.size(); ++i) {  // finite, of a sensible size, in order, exact
        if (!std::isfinite(episodes[i].episode_return) || std::fabs(episodes[i].episode_return) > 1e300) std::abort();
        if (episodes[i].env_steps < 0 || episodes[i].env_steps > double(max_curve_steps) ||
            (i > 0 && episodes[i].env_steps < episodes[i - 1].env_steps))
            std::abort();
    }
    return 0;
}

#include "replay_main.hpp"  // without libFuzzer: a main() that replays files
