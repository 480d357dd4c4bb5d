// examples/curve_csv.hpp: reading a training curve, the CSV that `--csv` writes (env_steps,episode,
// return: a header, then one line per finished episode), for examples/seed_band.cpp; apart so that
// its fuzz target (tests/fuzz/fuzz_curve_csv.cpp) reads exactly what seed_band reads.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

// The most steps a curve may count: seed_band holds them in doubles, which count exactly up to 2^53
// (the programs' budget stops at 2^40).
constexpr long long max_curve_steps = 1LL << 53;

struct Episode {
    double env_steps, episode_return;
};

// The episodes of a curve's text, or none and `error` naming `name` and the line that is wrong:
// a line that is not three numbers, steps above max_curve_steps, a return that is not finite or so
// large that a mean of 20 could overflow, steps below 0 or going backwards (the curve is read in
// order), no episodes.
inline std::vector<Episode> parse_curve(const std::string& text, const std::string& name, std::string& error) {
    std::istringstream in(text);
    std::vector<Episode> episodes;
    std::string line;
    std::getline(in, line);  // the header
    for (int number = 2; std::getline(in, line); ++number) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty()) continue;
        const std::string where = name + ":" + std::to_string(number) + ": ";
        if (line.find('\0') != std::string::npos) { error = where + "a NUL byte"; return {}; }
        // strtoll says when a number does not fit (sscanf's %lld does not: it gave 2^63 - 1 for any
        // larger count, which seed_band then printed as a negative one).
        const char* field = line.c_str();
        char* end = nullptr;
        errno = 0;
        const long long steps = std::strtoll(field, &end, 10);
        const bool steps_fit = errno != ERANGE;
        bool three = end != field && *end == ',';
        double episode_return = 0;
        if (three) {
            field = end + 1;
            errno = 0;
            std::strtoll(field, &end, 10);  // the episode's number, not used
            three = end != field && *end == ',' && errno != ERANGE;
        }
        if (three) {
            field = end + 1;
            episode_return = std::strtod(field, &end);
            three = end != field && *end == '\0';
        }
        if (!three) {
            error = where + "not env_steps,episode,return: '" + line.substr(0, 80) + "'";
            return {};
        }
        if ((!steps_fit && steps > 0) || steps > max_curve_steps) {
            error = where + "env_steps in '" + line.substr(0, 80) + "' above 2^53 = " + std::to_string(max_curve_steps) +
                    ", more than a double holds exactly";
            return {};
        }
        if (!std::isfinite(episode_return) || std::fabs(episode_return) > 1e300) {
            error = where + "the return in '" + line.substr(0, 80) + "' is not a finite number of a sensible size";
            return {};
        }
        if (steps < 0 || (!episodes.empty() && double(steps) < episodes.back().env_steps)) {
            error = where + "env_steps go backwards or below 0";
            return {};
        }
        episodes.push_back({double(steps), episode_return});
    }
    if (episodes.empty()) error = name + ": no episodes";
    return episodes;
}
