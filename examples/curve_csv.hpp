// examples/curve_csv.hpp: reading a training curve, the CSV that `--csv` writes (env_steps,episode,
// return: a header, then one line per finished episode), for examples/seed_band.cpp; apart so that
// its fuzz target (tests/fuzz/fuzz_curve_csv.cpp) reads exactly what seed_band reads.
#pragma once

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

struct Episode {
    double env_steps, episode_return;
};

// The episodes of a curve's text, or none and `error` naming `name` and the line that is wrong:
// a line that is not three numbers, a return that is not finite or so large that a mean of 20
// could overflow, steps below 0 or going backwards (the curve is read in order), no episodes.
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
        long long steps = 0;
        int episode = 0;
        double episode_return = 0;
        char rest = 0;
        if (std::sscanf(line.c_str(), "%lld,%d,%lf%c", &steps, &episode, &episode_return, &rest) != 3) {
            error = where + "not env_steps,episode,return: '" + line.substr(0, 80) + "'";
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
