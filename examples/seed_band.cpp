// examples/seed_band.cpp: the learning curves of several seeds as one picture, the median and the
// interquartile band (the middle half of the seeds), so that one lucky or unlucky seed does not
// pass for the rule. `make figures` runs it on 10 seeds of each program.
//
//   seed_band TITLE THRESHOLD OUT.svg RUN1.csv RUN2.csv ...
//
// Each CSV is what `--csv` writes (env_steps,episode,return, one line per finished episode). At
// each of 120 points along the environment steps, a run's value is the mean return of its last 20
// episodes finished by then; the figure shows, over the runs, the median and the 25th and 75th
// percentiles of those values (linear between order statistics, as numpy's default).
#include "ppo.hpp"  // for write_file: the figure is written whole or not at all

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Episode {
    double env_steps, episode_return;
};

std::vector<Episode> read_curve(const std::string& path) {
    std::ifstream in(path);
    std::vector<Episode> episodes;
    std::string line;
    std::getline(in, line);  // the header
    while (std::getline(in, line)) {
        long long steps = 0;
        int episode = 0;
        double episode_return = 0;
        if (std::sscanf(line.c_str(), "%lld,%d,%lf", &steps, &episode, &episode_return) == 3)
            episodes.push_back({double(steps), episode_return});
    }
    return episodes;
}

// The mean return of the last 20 episodes finished by `steps` (NaN before the first one).
double recent_mean(const std::vector<Episode>& run, double steps) {
    const auto end = std::upper_bound(run.begin(), run.end(), steps,
                                      [](double s, const Episode& e) { return s < e.env_steps; });
    const long n = std::min<long>(20, long(end - run.begin()));
    if (n == 0) return std::nan("");
    double sum = 0;
    for (auto it = end - n; it != end; ++it) sum += it->episode_return;
    return sum / double(n);
}

// The q-quantile of sorted values, linear between order statistics.
double quantile(const std::vector<double>& sorted, double q) {
    const double at = q * double(sorted.size() - 1);
    const std::size_t low = std::size_t(std::floor(at));
    const std::size_t high = std::min(low + 1, sorted.size() - 1);
    return sorted[low] + (at - double(low)) * (sorted[high] - sorted[low]);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 5) {
        std::fprintf(stderr, "usage: %s TITLE THRESHOLD OUT.svg RUN1.csv [RUN2.csv ...]\n", argv[0]);
        return 2;
    }
    const std::string title = argv[1], out_path = argv[3];
    const double threshold = std::strtod(argv[2], nullptr);
    std::vector<std::vector<Episode>> runs;
    double x_max = 1;
    for (int a = 4; a < argc; ++a) {
        runs.push_back(read_curve(argv[a]));
        if (runs.back().empty()) { std::fprintf(stderr, "%s: no episodes in %s\n", argv[0], argv[a]); return 1; }
        x_max = std::max(x_max, runs.back().back().env_steps);
    }

    // The three curves: 25th percentile, median, 75th percentile at each point.
    constexpr int points = 120;
    std::vector<double> xs, low, mid, high;
    for (int k = 1; k <= points; ++k) {
        const double x = x_max * k / points;
        std::vector<double> values;
        for (const auto& run : runs) {
            const double v = recent_mean(run, x);
            if (!std::isnan(v)) values.push_back(v);
        }
        if (values.size() < runs.size()) continue;  // only where every run has finished an episode
        std::sort(values.begin(), values.end());
        xs.push_back(x);
        low.push_back(quantile(values, 0.25));
        mid.push_back(quantile(values, 0.5));
        high.push_back(quantile(values, 0.75));
    }
    double y_min = threshold, y_max = threshold;
    for (std::size_t i = 0; i < xs.size(); ++i) {
        y_min = std::min(y_min, low[i]);
        y_max = std::max(y_max, high[i]);
    }
    if (y_max - y_min < 1e-9) { y_min -= 1; y_max += 1; }

    const double width = 720, height = 440, left = 70, right = 20, top = 60, bottom = 50;
    auto sx = [&](double x) { return left + x / x_max * (width - left - right); };
    auto sy = [&](double y) { return top + (y_max - y) / (y_max - y_min) * (height - top - bottom); };
    std::ostringstream svg;
    svg.setf(std::ios::fixed);
    svg.precision(1);
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        << "<text x=\"" << width / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">" << title << "</text>\n"
        << "<text x=\"" << width / 2 << "\" y=\"44\" text-anchor=\"middle\">median of " << runs.size()
        << " seeds (line) and their middle half (band): mean return of the last 20 training episodes</text>\n";
    svg << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << width - left - right << "\" height=\""
        << height - top - bottom << "\" fill=\"none\" stroke=\"#ccc\"/>\n";
    svg << "<text x=\"" << left - 6 << "\" y=\"" << top + 4 << "\" text-anchor=\"end\">" << y_max << "</text>\n"
        << "<text x=\"" << left - 6 << "\" y=\"" << height - bottom << "\" text-anchor=\"end\">" << y_min << "</text>\n"
        << "<text x=\"" << width - right << "\" y=\"" << height - bottom + 16 << "\" text-anchor=\"end\">"
        << (long long)x_max << " environment steps</text>\n";
    svg << "<line x1=\"" << left << "\" y1=\"" << sy(threshold) << "\" x2=\"" << width - right << "\" y2=\"" << sy(threshold)
        << "\" stroke=\"#999\" stroke-dasharray=\"6 4\"/>\n";
    svg << "<polygon fill=\"#9ecae1\" fill-opacity=\"0.6\" stroke=\"none\" points=\"";
    for (std::size_t i = 0; i < xs.size(); ++i) svg << sx(xs[i]) << "," << sy(high[i]) << " ";
    for (std::size_t i = xs.size(); i-- > 0;) svg << sx(xs[i]) << "," << sy(low[i]) << " ";
    svg << "\"/>\n<polyline fill=\"none\" stroke=\"#08519c\" stroke-width=\"2\" points=\"";
    for (std::size_t i = 0; i < xs.size(); ++i) svg << sx(xs[i]) << "," << sy(mid[i]) << " ";
    svg << "\"/>\n</svg>\n";

    const std::string error = ppo::write_file(out_path, svg.str());
    if (!error.empty()) { std::fprintf(stderr, "%s: %s\n", argv[0], error.c_str()); return 1; }
    return 0;
}
