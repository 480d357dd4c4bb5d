// examples/seed_band.cpp: the learning curves of several seeds as one picture, the median and the
// interquartile band (the middle half of the seeds), so that one lucky or unlucky seed does not
// pass for the rule. `make figures` runs it on 10 seeds of each program (`make seed-bands`), and on
// 10 seeds of each of a few settings side by side (`make tuning-bands`, tutorial chapter 5).
//
//   seed_band TITLE THRESHOLD OUT.svg RUN1.csv RUN2.csv ...
//   seed_band TITLE THRESHOLD OUT.svg --group LABEL RUN.csv ... --group LABEL RUN.csv ...
//
// Each CSV is what `--csv` writes (env_steps,episode,return, one line per finished episode). At
// each of 120 points along the environment steps, a run's value is the mean return of its last 20
// episodes finished by then; the figure shows, over the runs of a group, the median and the 25th
// and 75th percentiles of those values (linear between order statistics, as numpy's default).
// For each group it also prints those three numbers at a quarter, half and all of the steps, so
// that a text can quote the figure and `make check-numbers` can check it.
#include "ppo.hpp"
#define PPO_TOOLS_IMPLEMENTATION  // a program of one file: the tools' plain functions here
#include "tools/ppo_tools.hpp"  // for write_file (the figure is written whole or not at all), one_file and svg_escaped
#include "examples/curve_csv.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

// A run's curve, or an empty one and `error` saying which file and line is wrong. Refused: what is
// not a regular file (a folder; a FIFO, which would block the read), and what parse_curve refuses
// (examples/curve_csv.hpp).
std::vector<Episode> read_curve(const std::string& path, std::string& error) {
    std::error_code code;
    const auto status = std::filesystem::status(path, code);
    if (code || !std::filesystem::exists(status)) { error = path + ": no such file"; return {}; }
    if (!std::filesystem::is_regular_file(status)) { error = path + ": not a regular file"; return {}; }
    std::ifstream in(path, std::ios::binary);
    if (!in) { error = path + ": cannot be read"; return {}; }
    std::stringstream text;
    text << in.rdbuf();
    return parse_curve(text.str(), path, error);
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

// One setting's runs: its label in the legend (empty: a single unnamed group) and their curves.
struct Group {
    std::string label;
    std::vector<std::vector<Episode>> runs;
};

// The 25th percentile, median and 75th percentile over a group's runs at `steps` (false where some
// run has not finished an episode yet).
bool band_at(const Group& group, double steps, double& low, double& mid, double& high) {
    std::vector<double> values;
    for (const auto& run : group.runs) {
        const double v = recent_mean(run, steps);
        if (std::isnan(v)) return false;
        values.push_back(v);
    }
    std::sort(values.begin(), values.end());
    low = quantile(values, 0.25), mid = quantile(values, 0.5), high = quantile(values, 0.75);
    return true;
}

int main(int argc, char** argv) {
    if (argc < 5) {
        std::fprintf(stderr, "usage: %s TITLE THRESHOLD OUT.svg [--group LABEL] RUN1.csv [RUN2.csv ...] [--group LABEL RUN.csv ...]\n", argv[0]);
        return 2;
    }
    const std::string title = argv[1], out_path = argv[3];
    char* threshold_end = nullptr;
    const double threshold = std::strtod(argv[2], &threshold_end);
    if (argv[2][0] == '\0' || *threshold_end != '\0' || !std::isfinite(threshold) || std::fabs(threshold) > 1e300) {
        std::fprintf(stderr, "%s: THRESHOLD '%s' is not a finite number\n", argv[0], argv[2]);
        return 2;
    }
    // The figure is an SVG, and never one of the inputs (with OUT left out, the first run's CSV
    // would be taken for it and replaced).
    if (out_path.size() < 5 || out_path.compare(out_path.size() - 4, 4, ".svg") != 0) {
        std::fprintf(stderr, "%s: OUT.svg must end in .svg, not '%s' (the order is TITLE THRESHOLD OUT.svg RUN.csv ...)\n", argv[0], out_path.c_str());
        return 2;
    }
    for (int a = 4; a < argc; ++a) {
        if (std::string(argv[a]) == "--group") { ++a; continue; }  // and its label
        if (ppo::one_file(argv[a], out_path)) {
            std::fprintf(stderr, "%s: OUT.svg '%s' is also an input (%s): it would be replaced\n", argv[0], out_path.c_str(), argv[a]);
            return 2;
        }
    }
    std::vector<Group> groups;
    double x_max = 1;
    for (int a = 4; a < argc; ++a) {
        if (std::string(argv[a]) == "--group") {
            if (a + 1 >= argc) { std::fprintf(stderr, "%s: --group needs a LABEL\n", argv[0]); return 2; }
            groups.push_back({argv[++a], {}});
            continue;
        }
        if (groups.empty()) groups.push_back({"", {}});
        std::string error;
        groups.back().runs.push_back(read_curve(argv[a], error));
        if (!error.empty()) { std::fprintf(stderr, "%s: %s\n", argv[0], error.c_str()); return 1; }
        x_max = std::max(x_max, groups.back().runs.back().back().env_steps);
    }
    for (const Group& group : groups)
        if (group.runs.empty()) { std::fprintf(stderr, "%s: group '%s' has no runs\n", argv[0], group.label.c_str()); return 2; }

    // Each group's three curves: 25th percentile, median, 75th percentile at each point.
    constexpr int points = 120;
    struct Band { std::vector<double> xs, low, mid, high; };
    std::vector<Band> bands(groups.size());
    double y_min = threshold, y_max = threshold;
    for (std::size_t g = 0; g < groups.size(); ++g) {
        for (int k = 1; k <= points; ++k) {
            const double x = x_max * k / points;
            double low, mid, high;
            if (!band_at(groups[g], x, low, mid, high)) continue;  // only where every run has finished an episode
            bands[g].xs.push_back(x), bands[g].low.push_back(low), bands[g].mid.push_back(mid), bands[g].high.push_back(high);
            y_min = std::min(y_min, low), y_max = std::max(y_max, high);
        }
        std::printf("%s%s%zu seeds:", groups[g].label.c_str(), groups[g].label.empty() ? "" : ", ", groups[g].runs.size());
        for (const int quarter : {1, 2, 4}) {
            double low, mid, high;
            const double x = x_max * quarter / 4;
            if (band_at(groups[g], x, low, mid, high))
                std::printf("  at %lld steps median %.1f (%.1f to %.1f)", (long long)x, mid, low, high);
            else
                std::printf("  at %lld steps (not every run has an episode)", (long long)x);
        }
        std::printf("\n");
    }
    if (y_max - y_min < 1e-9) { y_min -= 1; y_max += 1; }

    const double width = 720, left = 70, right = 20, top = 60, bottom = groups.size() > 1 ? 70 : 50;
    const double height = 390 + bottom;
    auto sx = [&](double x) { return left + x / x_max * (width - left - right); };
    auto sy = [&](double y) { return top + (y_max - y) / (y_max - y_min) * (height - top - bottom); };
    // Blue, orange, green, purple (ColorBrewer): line, and a lighter band.
    const char* line_colors[] = {"#08519c", "#d94801", "#238b45", "#6a51a3"};
    const char* band_colors[] = {"#9ecae1", "#fdae6b", "#a1d99b", "#bcbddc"};
    std::ostringstream svg;
    svg.setf(std::ios::fixed);
    svg.precision(1);
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        << "<text x=\"" << width / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">" << ppo::svg_escaped(title) << "</text>\n"
        << "<text x=\"" << width / 2 << "\" y=\"44\" text-anchor=\"middle\">median of " << groups[0].runs.size()
        << " seeds (line) and their middle half (band): mean return of the last 20 training episodes</text>\n";
    svg << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << width - left - right << "\" height=\""
        << height - top - bottom << "\" fill=\"none\" stroke=\"#ccc\"/>\n";
    svg << "<text x=\"" << left - 6 << "\" y=\"" << top + 4 << "\" text-anchor=\"end\">" << y_max << "</text>\n"
        << "<text x=\"" << left - 6 << "\" y=\"" << height - bottom << "\" text-anchor=\"end\">" << y_min << "</text>\n"
        << "<text x=\"" << width - right << "\" y=\"" << height - bottom + 16 << "\" text-anchor=\"end\">"
        << (long long)x_max << " environment steps</text>\n";
    svg << "<line x1=\"" << left << "\" y1=\"" << sy(threshold) << "\" x2=\"" << width - right << "\" y2=\"" << sy(threshold)
        << "\" stroke=\"#999\" stroke-dasharray=\"6 4\"/>\n";
    for (std::size_t g = 0; g < groups.size(); ++g) {
        const Band& b = bands[g];
        svg << "<polygon fill=\"" << band_colors[g % 4] << "\" fill-opacity=\"" << (groups.size() > 1 ? 0.35 : 0.6)
            << "\" stroke=\"none\" points=\"";
        for (std::size_t i = 0; i < b.xs.size(); ++i) svg << sx(b.xs[i]) << "," << sy(b.high[i]) << " ";
        for (std::size_t i = b.xs.size(); i-- > 0;) svg << sx(b.xs[i]) << "," << sy(b.low[i]) << " ";
        svg << "\"/>\n";
    }
    for (std::size_t g = 0; g < groups.size(); ++g) {
        const Band& b = bands[g];
        svg << "<polyline fill=\"none\" stroke=\"" << line_colors[g % 4] << "\" stroke-width=\"2\" points=\"";
        for (std::size_t i = 0; i < b.xs.size(); ++i) svg << sx(b.xs[i]) << "," << sy(b.mid[i]) << " ";
        svg << "\"/>\n";
        if (!groups[g].label.empty()) {  // the legend, one row under the frame
            const double x = left + 200.0 * double(g), y = height - bottom + 34;
            svg << "<line x1=\"" << x << "\" y1=\"" << y - 4 << "\" x2=\"" << x + 24 << "\" y2=\"" << y - 4
                << "\" stroke=\"" << line_colors[g % 4] << "\" stroke-width=\"2\"/>\n<text x=\"" << x + 30 << "\" y=\""
                << y << "\">" << ppo::svg_escaped(groups[g].label) << "</text>\n";
        }
    }
    svg << "</svg>\n";

    const std::string error = ppo::write_file(out_path, svg.str());
    if (!error.empty()) { std::fprintf(stderr, "%s: %s\n", argv[0], error.c_str()); return 1; }
    return 0;
}
