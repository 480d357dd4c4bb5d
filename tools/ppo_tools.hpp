// tools/ppo_tools.hpp: what the programs add to ppo.hpp: the command line, the pictures, and the
// defended writing of every file a run makes. None of it is PPO; ppo.hpp is, and trains, saves and
// loads without this file. It stands apart so that a learner reading ppo.hpp meets the algorithm
// alone, and an engineer who embeds ppo.hpp takes none of this machinery along.
//
// ---- Use --------------------------------------------------------------------------------------------
//     #include "ppo.hpp"
//     #include "tools/ppo_tools.hpp"
//     int main(int argc, char** argv) { return ppo::run<Config>(ppo::parse_options(argc, argv)); }
// run() of the command line's Options (below) is ppo.hpp's run with this file's Outputs. The plain
// functions here are compiled in one file of the program only, stb's way: that file says
//     #define PPO_TOOLS_IMPLEMENTATION
//     #include "tools/ppo_tools.hpp"
// (tools/ppo_tools.cpp is that file; the Makefile compiles it once, into build/ppo_tools.o, so a
// changed constant recompiles none of this). Every other file sees the declarations alone.
//
// ---- What it holds --------------------------------------------------------------------------------
//   1. The files a run writes: write_file (a temporary of its own, locked, flushed to the disk,
//      renamed over the name; devices, links and folders refused; a trained agent kept if the
//      rename fails; leftovers of a killed save removed), check_output (can a name be written,
//      asked before training), one_file (two names, one file?).
//   2. The pictures: the training curve (CSV and SVG), the statistics of every update (CSV and a
//      dashboard), the replay (an animated SVG), and one sample's graph (--graph).
//   3. The command line: Options, parse_options (a bad flag: what was wrong, exit 2), --help,
//      --config (the configuration a run uses, default or changed), and Outputs, which write what
//      the flags ask for at the points ppo.hpp's run_shape gives them.
#ifndef PPO_TOOLS_HPP
#define PPO_TOOLS_HPP

#include "ppo.hpp"

#ifdef PPO_TOOLS_IMPLEMENTATION
#include <filesystem>  // the files a run writes, and the command line's checks of them
#if __has_include(<unistd.h>)
#include <fcntl.h>     // open: a leftover temporary, without following a link
#include <signal.h>    // kill(pid, 0): is a temporary's writer still running; SIGXFSZ ignored
#include <sys/file.h>  // flock: a temporary is locked while it is written
#include <sys/stat.h>  // stat: who owns an output, and its mode
#include <unistd.h>    // fsync, geteuid, pathconf (POSIX)
#define PPO_HAVE_POSIX 1
#endif
#endif

namespace ppo {

// The plain functions, declared (defined below, in PPO_TOOLS_IMPLEMENTATION's file only).
// Every file the programs write goes through write_file; returns an empty string on success, else
// what went wrong. With `keep_if_not_renamed` (a trained agent, the only copy), a temporary that
// was written whole but could not be renamed is kept, and the message says where.
std::string write_file(const std::string& path, const void* data, std::size_t size, bool keep_if_not_renamed = false);
std::string write_file(const std::string& path, const std::string& text);
std::string check_output(const std::string& path);   // before training: can PATH be written? ("" if so, else why not)
bool one_file(const std::string& a, const std::string& b);  // will two names be one file?

// =================================================================================================
// 1. The files a run writes
// =================================================================================================
// ppo.hpp's write_file_plainly writes a file whole or not at all. A shared machine asks more: two
// runs saving to one name, a link planted where the temporary will be, a save killed half way, a
// power cut after the rename, a file of another user's in /tmp. Each is answered below, where it
// is met.

#ifdef PPO_TOOLS_IMPLEMENTATION
// The temporary is PATH.tmp-<writer's pid>-<16 hex digits> (PATH.tmp-<16 hex digits> without
// POSIX), a name of this write's own, created exclusively ("x": it fails rather than open anything
// already there, a link included), so two runs saving to one path, or a link planted at the name,
// cannot make it write anywhere else. A name must fit the folder's limit (255 bytes on most
// systems): for an output whose name is too long to take the suffix, the temporary keeps only as
// much of its start as fits.
inline std::FILE* create_temporary(const std::string& path, std::string& temporary) {
    static std::uint64_t counter = 0;
    const auto now = std::uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
    Rng rng(now ^ (std::uint64_t(reinterpret_cast<std::uintptr_t>(&counter)) << 16) ^ (++counter * 0x9e3779b97f4a7c15ULL));
    const std::size_t slash = path.rfind('/'), start = slash == std::string::npos ? 0 : slash + 1;
    std::size_t name_max = 255;
#ifdef PPO_HAVE_POSIX
    const long limit = pathconf(start == 0 ? "." : path.substr(0, start).c_str(), _PC_NAME_MAX);
    if (limit > 0) name_max = std::size_t(limit);
    const std::string marker = ".tmp-" + std::to_string(getpid()) + "-";
#else
    const std::string marker = ".tmp-";
#endif
    const std::size_t suffix_length = marker.size() + 16;  // the marker and 16 hex digits
    const std::string stem = path.size() - start + suffix_length <= name_max || name_max <= suffix_length
                                 ? path
                                 : path.substr(0, start + name_max - suffix_length);
    for (int attempt = 0; attempt < 16; ++attempt) {
        char digits[17];
        std::snprintf(digits, sizeof digits, "%016llx", (unsigned long long)rng.next());
        temporary = stem + marker + digits;
        std::FILE* file = std::fopen(temporary.c_str(), "wbx");
        if (!file && errno != EEXIST) return nullptr;
        if (!file) continue;
#ifdef PPO_HAVE_POSIX
        // Locked until it is closed: remove_stale_temporaries leaves a locked temporary alone, which
        // protects a writer it cannot see by its pid (another machine or pid namespace sharing the
        // folder). One removed in the instant before the lock is given up for a new name.
        struct stat info {};
        if (flock(fileno(file), LOCK_EX) == 0 && fstat(fileno(file), &info) == 0 && info.st_nlink == 0) {
            std::fclose(file);
            continue;
        }
#endif
        return file;
    }
    return nullptr;
}

// An output must be a regular file or not exist yet: renaming over a device (/dev/null), a pipe
// or a folder would replace it. Returns an empty string if it is, else why not.
inline std::string not_replaceable(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code error;
    const fs::file_status status = fs::symlink_status(path, error);
    if (fs::exists(status) && !fs::is_regular_file(status))
        return path + " exists and is not a regular file (a device, a folder, a link or a pipe): it is not replaced";
    return "";
}

// Will two names be one file? Two names of one existing file (links), or two spellings of where a
// file that does not exist yet will be (a and ./a, a folder's .., absolute and relative, a folder
// reached through a link): compared as the system will resolve them, not as they are written.
bool one_file(const std::string& a, const std::string& b) {
    namespace fs = std::filesystem;
    auto where = [](const std::string& name) {
        std::error_code error;
        const fs::path absolute = fs::absolute(name, error);
        const fs::path resolved = fs::weakly_canonical(absolute, error);
        return error ? absolute.lexically_normal() : resolved;
    };
    std::error_code error;
    if (a == b || where(a) == where(b) || fs::equivalent(a, b, error)) return true;
    // Names of files not made yet: the same name in one folder reached by two paths (a bind
    // mount; a link is resolved above) will be one file too.
    const fs::path pa = where(a), pb = where(b);
    return pa.filename() == pb.filename() && fs::equivalent(pa.parent_path(), pb.parent_path(), error);
}

// Before training: can PATH be written at all? (A temporary is made in its folder and removed.)
// Returns an empty string if so, else why not.
std::string check_output(const std::string& path) {
    namespace fs = std::filesystem;
    const std::string unusable = not_replaceable(path);
    if (!unusable.empty()) return unusable;
    std::error_code error;
    fs::path folder = fs::path(path).parent_path();
    if (folder.empty()) folder = ".";
    if (!fs::is_directory(folder, error)) return "the folder " + folder.string() + " does not exist";
#ifdef PPO_HAVE_POSIX
    // The probe below shortens a name too long for its temporary's suffix, so it would pass where
    // the file's own name cannot be made (both renames would fail after training).
    const std::string name = fs::path(path).filename().string();
    const long name_max = pathconf(folder.c_str(), _PC_NAME_MAX);
    if (name_max > 0 && name.size() > std::size_t(name_max))
        return "the name " + name.substr(0, 24) + "... is " + std::to_string(name.size()) + " bytes long; this folder allows at most " +
               std::to_string(name_max);
#endif
    std::string probe;
    std::FILE* file = create_temporary(path, probe);
    if (!file) return "cannot write in " + folder.string() + ": " + std::strerror(errno);
    std::fclose(file);
    std::remove(probe.c_str());
#ifdef PPO_HAVE_POSIX
    // The write renames its temporary over PATH. In a folder with the sticky bit (as /tmp) only the
    // file's owner, the folder's or root may replace a file: otherwise that rename would fail after
    // training, not now.
    struct stat file_info {}, folder_info {};
    if (::stat(path.c_str(), &file_info) == 0 && ::stat(folder.c_str(), &folder_info) == 0 &&
        (folder_info.st_mode & S_ISVTX) != 0 && geteuid() != 0 && file_info.st_uid != geteuid() &&
        folder_info.st_uid != geteuid())
        return path + " belongs to another user, in a folder where only its owner may replace it (sticky: " + folder.string() + ")";
    // A file marked immutable or append-only (chattr +i, +a) cannot be replaced either; opening it
    // for writing (nothing is written) is refused with EPERM alone, where a file that is merely
    // read-only gives EACCES and can be replaced.
    const int existing = open(path.c_str(), O_WRONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    if (existing >= 0) close(existing);
    else if (errno == EPERM) return path + " is marked immutable or append-only (chattr): it cannot be replaced";
#endif
    return "";
}

#ifdef PPO_HAVE_POSIX
// A save killed before its rename (kill -9, a power cut) leaves its temporary behind, whole or not.
// The next save of the same PATH, once its own rename has succeeded, removes such leftovers, only
// what is provably one: a name of PATH's temporaries (as create_temporary makes them, with a pid,
// PATH whole), a regular file (not a link) of this user, whose writer is gone (no process has its
// pid, and nothing holds its lock). Anything else is left as it is.
inline void remove_stale_temporaries(const std::string& path) {
    const std::size_t slash = path.rfind('/'), start = slash == std::string::npos ? 0 : slash + 1;
    const std::string folder = start == 0 ? "." : path.substr(0, start), hex = "0123456789abcdef";
    std::error_code error;
    for (std::filesystem::directory_iterator it(folder, error), end; !error && it != end; it.increment(error)) {
        const std::string name = it->path().filename().string();
        const std::size_t marker = name.rfind(".tmp-");  // then <pid>-<16 digits>
        if (marker == std::string::npos || name.size() < marker + 7 + 16 || name[name.size() - 17] != '-') continue;
        const std::size_t digits = name.size() - 16;
        const std::string pid = name.substr(marker + 5, digits - 1 - (marker + 5));
        if (pid.size() > 9 || pid[0] == '0' || pid.find_first_not_of("0123456789") != std::string::npos ||
            name.find_first_not_of(hex, digits) != std::string::npos)
            continue;
        // Another output's, or PATH's cut short (which another output's may be too): left alone.
        if (name.compare(0, marker, path, start, std::string::npos) != 0) continue;
        const std::string temporary = path + name.substr(marker);
        if (std::stol(pid) == getpid() || kill(pid_t(std::stol(pid)), 0) == 0 || errno != ESRCH) continue;  // its writer runs
        struct stat named {}, opened {};
        if (lstat(temporary.c_str(), &named) != 0 || !S_ISREG(named.st_mode) || named.st_uid != geteuid()) continue;
        const int file = open(temporary.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
        if (file < 0) continue;
        // Removed while locked, and only if the name still is the file looked at.
        if (fstat(file, &opened) == 0 && opened.st_dev == named.st_dev && opened.st_ino == named.st_ino &&
            flock(file, LOCK_EX | LOCK_NB) == 0)
            unlink(temporary.c_str());
        close(file);
    }
}
#endif

// Every file the programs write (checkpoint, CSV, SVG) goes through here: written to a temporary,
// then renamed over PATH. Returns an empty string on success, else what went wrong. With
// `keep_if_not_renamed` (a trained agent, the only copy) a temporary that was written whole but
// could not be renamed is kept, and the message says where.
std::string write_file(const std::string& path, const void* data, std::size_t size, bool keep_if_not_renamed) {
    const std::string unusable = not_replaceable(path);  // the rest fails below if it must
    if (!unusable.empty()) return unusable;
    std::string temporary;
    std::FILE* file = create_temporary(path, temporary);
    if (!file) return "cannot write " + temporary + ": " + std::strerror(errno);
#ifdef PPO_HAVE_POSIX
    // A file replaced keeps its mode: a checkpoint made private (0600) stays private.
    struct stat old_info {};
    if (::stat(path.c_str(), &old_info) == 0 && S_ISREG(old_info.st_mode)) fchmod(fileno(file), old_info.st_mode & 07777);
#endif
    // Written, then flushed to the disk before the rename: otherwise a power cut soon after could
    // leave the new name on a file whose bytes never reached the disk. Standard C++ has no way to
    // ask for that, POSIX has fsync; elsewhere the data reaches the operating system only.
    bool written = std::fwrite(data, 1, size, file) == size && std::fflush(file) == 0;
#ifdef PPO_HAVE_POSIX
    written = written && fsync(fileno(file)) == 0;
#endif
    const int saved_errno = errno;
    if (std::fclose(file) != 0 || !written) {
        const std::string why = std::strerror(written ? errno : saved_errno);
        std::remove(temporary.c_str());
        return "writing " + temporary + " failed: " + why;
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        if (!keep_if_not_renamed) {
            std::remove(temporary.c_str());
            return "cannot rename " + temporary + " to " + path + ": " + why;
        }
        std::string kept = temporary;
#ifdef PPO_HAVE_POSIX
        // Kept under a name that no later save takes for a leftover temporary: PATH.kept-<digits>
        // (link, unlike rename, never replaces a file already there).
        const std::string other = temporary.substr(0, temporary.rfind(".tmp-")) + ".kept-" + temporary.substr(temporary.size() - 16);
        if (link(temporary.c_str(), other.c_str()) == 0) {
            unlink(temporary.c_str());
            kept = other;
        }
#endif
        return "cannot rename " + temporary + " to " + path + ": " + why + "; what it holds is kept in " + kept;
    }
#ifdef PPO_HAVE_POSIX
    remove_stale_temporaries(path);
#endif
    return "";
}
std::string write_file(const std::string& path, const std::string& text) {
    return write_file(path, text.data(), text.size());
}
#endif

// =================================================================================================
// 2. Pictures: the training curve (CSV and SVG), the statistics of every update (CSV and a
//    dashboard), the replay (an animated SVG) and one sample's graph (2.2)
// =================================================================================================
// The seed's plt.plot(rewards). We write the points as CSV, and draw the same figure as SVG
// (plain text, opens in any browser): each training episode's return as a light line, the mean
// of the last 20 as a dark one, the periodic deterministic evaluations in orange, and the
// threshold dashed, against environment steps. Training episodes sample their actions, so they
// score below the evaluations, which take the most likely action.

// The curve and the statistics as CSV; the curve, and the statistics with the curve, as SVG (their
// definitions, and the axes' and labels' helpers, are compiled once: PPO_TOOLS_IMPLEMENTATION).
std::string csv_text(const std::vector<CurvePoint>& curve);
std::string stats_csv_text(const std::vector<UpdateRecord>& log);
std::string svg_escaped(const std::string& text);
std::string svg_plot(const TrainResult& result, double threshold, const std::string& title);
std::string svg_dashboard(const TrainResult& result, double threshold, bool gaussian, double max_grad_norm, const std::string& title);

#ifdef PPO_TOOLS_IMPLEMENTATION
std::string csv_text(const std::vector<CurvePoint>& curve) {
    std::string s = "env_steps,episode,return\n";
    char line[96];
    for (const CurvePoint& p : curve) {
        std::snprintf(line, sizeof line, "%lld,%d,%.17g\n", p.env_steps, p.episode, p.episode_return);
        s += line;
    }
    return s;
}

// One row per update, CleanRL's statistics (each the mean over the update's minibatches) with what
// the update was given: read it with any spreadsheet, or see it drawn with --dashboard.
std::string stats_csv_text(const std::vector<UpdateRecord>& log) {
    std::string s = "update,env_steps,learning_rate_actor,learning_rate_critic,pg_loss,v_loss,entropy,approx_kl,old_approx_kl,"
                    "clipfrac,explained_variance,grad_norm,policy_std,mean_value,mean_return\n";
    char line[512];
    for (const UpdateRecord& u : log) {
        std::snprintf(line, sizeof line, "%lld,%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                      u.update, u.env_steps, u.learning_rate_actor, u.learning_rate_critic, u.stats.pg_loss, u.stats.v_loss,
                      u.stats.entropy, u.stats.approx_kl, u.stats.old_approx_kl, u.stats.clipfrac, u.explained_variance,
                      u.grad_norm, u.policy_std, u.mean_value, u.mean_return);
        s += line;
    }
    return s;
}

// A round step for about `target` ticks across `span`: 1, 2 or 5 times a power of ten.
inline double nice_step(double span, int target) {
    const double raw = span / target;
    const double power = std::pow(10.0, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 5.0, 10.0}) if (m * power >= raw) return m * power;
    return 10.0 * power;
}

// The round step after `step`: 1 -> 2 -> 5 -> 10 times the same power of ten.
inline double next_nice_step(double step) {
    const double power = std::pow(10.0, std::floor(std::log10(step) + 1e-9));
    const double m = std::round(step / power);
    return (m < 1.5 ? 2.0 : m < 3.5 ? 5.0 : 10.0) * power;
}

// A label's width, at most: the pictures place their labels by it, so that none runs past the edge
// of its panel, where a browser cuts it off. The viewer picks the font; these bounds (in ems, per
// class of characters) hold for DejaVu Sans Bold, the sans-serif most Linux systems fall back to,
// which is wider than its regular face and than Arial or Helvetica. Markup inside the text (a
// <tspan>) takes no room, an entity (&amp;) is one character, and any non-ASCII one counts widest.
inline double svg_text_width(const std::string& text, double font_size) {
    double ems = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        if (c == '<' || c == '&') {
            i = text.find(c == '<' ? '>' : ';', i);
            if (c == '&') ems += 0.9;
            if (i == std::string::npos) break;
        } else if (c >= 0x80) {
            if ((c & 0xC0) != 0x80) ems += 1.15;  // the first byte of a UTF-8 character, not the rest
        } else if (std::strchr(" !'(),-./:;I[\\]fijlrt|", c)) {
            ems += 0.5;
        } else if (std::strchr("%@MWmw", c)) {
            ems += 1.15;
        } else if ((c >= 'A' && c <= 'Z') || std::strchr("#+=>^~", c)) {
            ems += 0.9;
        } else {
            ems += 0.72;
        }
    }
    return ems * font_size;
}

// The labels of one axis' ticks, `step` apart, all written one way: with the decimals the step
// needs (ticks 0.00094 and 0.00096 must not both read 0.001). Where the step is very small or very
// large, every tick but 0 takes a short exponent instead (1.0e-4, not 1.0e-04), and every mantissa
// the digits the axis needs (9.50e-4 beside 1.05e-3, not 9.5e-4): one axis, one format.
inline std::vector<std::string> svg_tick_labels(const std::vector<double>& ticks, double step) {
    auto is_zero = [&](double v) { return std::abs(v) < 1e-9 * step; };
    const int step_power = int(std::floor(std::log10(step) + 1e-9));
    const bool exponent = !(step > 0.99e-4 && step < 0.99e6);
    int digits = 0;  // the mantissas': what the largest tick needs to tell its neighbours apart
    for (double v : ticks)
        if (!is_zero(v)) digits = std::max(digits, std::clamp(int(std::floor(std::log10(std::abs(v)) + 1e-9)) - step_power, 0, 16));
    std::vector<std::string> labels;
    char buf[48];
    for (double v : ticks) {
        if (is_zero(v)) {
            labels.push_back("0");
        } else if (!exponent) {
            std::snprintf(buf, sizeof buf, "%.*f", std::max(0, -step_power), v);
            labels.push_back(buf);
        } else {
            std::snprintf(buf, sizeof buf, "%.*e", digits, v);
            const std::string text = buf;
            const std::size_t e = text.find('e');
            labels.push_back(text.substr(0, e + 1) + std::to_string(std::atoi(text.c_str() + e + 1)));
        }
    }
    return labels;
}

// A panel's vertical axis, from lo to hi: 3 to 5 ticks at round numbers, the first and the last at
// the axis' ends, so that every value is inside. Values that are all positive and span more than a
// factor of 100 get a log axis, its ticks at powers of ten (written out where all of them are
// from 0.001 to 1000, else every one as 1e-4, 1e0, 1e4): on a linear one, all that is under a
// hundredth of the largest value lies on the floor, and a learner cannot read it (chapter 10's
// approx_kl, in the thousands at update 1, beside a peak a hundred times higher). A panel with 0 or a negative value stays linear, since a log axis
// has no place for them; its 0 is then a tick.
struct SvgAxis {
    double lo = 0, hi = 1;
    bool log = false;
    std::vector<double> ticks;
    std::vector<std::string> labels;
    double fraction(double v) const {  // 0 at lo, 1 at hi
        return log ? (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo)) : (v - lo) / (hi - lo);
    }
};

inline SvgAxis svg_axis(double lo, double hi) {
    SvgAxis axis;
    if (!(lo <= hi)) { lo = 0; hi = 1; }
    if (hi - lo <= 1e-12 * std::max(1.0, std::abs(hi))) {  // one value: room around it
        const double pad = hi != 0 ? 0.1 * std::abs(hi) : 0.5;
        lo -= pad;
        hi += pad;
    }
    if (lo > 0 && hi > 100 * lo) {
        axis.log = true;
        const int low = int(std::floor(std::log10(lo) + 1e-9)), high = int(std::ceil(std::log10(hi) - 1e-9));
        auto down = [](int e, int every) { return (e >= 0 ? e / every : -((-e + every - 1) / every)) * every; };
        auto up = [&](int e, int every) { return -down(-e, every); };
        int every = 1;  // decades from one tick to the next
        while ((up(high, every) - down(low, every)) / every > 4) ++every;
        const int first = down(low, every), last = up(high, every);
        axis.lo = std::pow(10.0, first);
        axis.hi = std::pow(10.0, last);
        const bool written_out = first >= -3 && last <= 3;
        char buf[16];
        for (int e = first; e <= last; e += every) {
            axis.ticks.push_back(std::pow(10.0, e));
            std::snprintf(buf, sizeof buf, "%.*f", std::max(0, -e), axis.ticks.back());
            axis.labels.push_back(written_out ? std::string(buf) : "1e" + std::to_string(e));
        }
        return axis;
    }
    // A little room beyond the values (not across 0), so that no line runs along the frame.
    const double pad = 0.01 * (hi - lo);
    lo = lo >= 0 ? std::max(0.0, lo - pad) : lo - pad;
    hi = hi <= 0 ? std::min(0.0, hi + pad) : hi + pad;
    double step = nice_step(hi - lo, 4);
    long long k0 = 0, k1 = 0;
    for (;;) {
        k0 = (long long)std::floor(lo / step + 1e-9);
        k1 = std::max(k0 + 1, (long long)std::ceil(hi / step - 1e-9));
        if (k1 - k0 <= 4) break;
        step = next_nice_step(step);
    }
    axis.lo = double(k0) * step;
    axis.hi = double(k1) * step;
    for (long long k = k0; k <= k1; ++k) axis.ticks.push_back(double(k) * step);
    axis.labels = svg_tick_labels(axis.ticks, step);
    return axis;
}

// Text for an SVG (a title, a label): &, < and > written as entities, so that any text (an
// environment's own name in it, say) keeps the file valid XML and is shown as it reads.
// Any bytes as an SVG element's text (never an attribute's): & < > as entities; a well-formed UTF-8
// character as it is; every byte that is not one (a file name may hold any bytes), and every control
// character, which XML does not allow, as the four visible characters \xHH, so the picture stays
// well formed and the name readable.
std::string svg_escaped(const std::string& text) {
    std::string out;
    auto byte_text = [&](unsigned char c) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\x%02X", c);
        out += buf;
    };
    for (std::size_t i = 0; i < text.size();) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        if (c == '&') out += "&amp;";
        else if (c == '<') out += "&lt;";
        else if (c == '>') out += "&gt;";
        else if (c < 0x20 || c == 0x7F) byte_text(c);
        else if (c < 0x80) out += char(c);
        else {
            // The length of the sequence c starts, and the smallest code point it may encode (so
            // an overlong form is refused), then its continuation bytes.
            const int length = c >= 0xC2 && c <= 0xDF ? 2 : c >= 0xE0 && c <= 0xEF ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
            std::uint32_t code = length == 2 ? c & 0x1Fu : length == 3 ? c & 0x0Fu : c & 0x07u;
            bool ok = length > 0 && i + std::size_t(length) <= text.size();
            for (int k = 1; ok && k < length; ++k) {
                const unsigned char next = static_cast<unsigned char>(text[i + std::size_t(k)]);
                ok = (next & 0xC0) == 0x80;
                code = (code << 6) | (next & 0x3Fu);
            }
            ok = ok && !(length == 3 && code < 0x800) && !(length == 4 && (code < 0x10000 || code > 0x10FFFF)) &&
                 !(code >= 0xD800 && code <= 0xDFFF) && !(code >= 0x80 && code <= 0x9F) &&  // surrogates, C1 controls
                 code != 0xFFFE && code != 0xFFFF;  // not characters in XML
            if (ok) {
                out.append(text, i, std::size_t(length));
                i += std::size_t(length);
                continue;
            }
            byte_text(c);
        }
        ++i;
    }
    return out;
}

std::string svg_plot(const TrainResult& result, double threshold, const std::string& title) {
    const std::vector<CurvePoint>& curve = result.curve;
    double x_max = 1, y_min = threshold, y_max = threshold;
    auto include = [&](long long env_steps, double episode_return) {
        x_max = std::max(x_max, double(env_steps));
        y_min = std::min(y_min, episode_return);
        y_max = std::max(y_max, episode_return);
    };
    for (const CurvePoint& p : curve) include(p.env_steps, p.episode_return);
    for (const EvaluationPoint& p : result.evaluations) include(p.env_steps, p.mean_return);
    if (y_max - y_min < 1e-9) { y_min -= 1; y_max += 1; }
    const double xs = nice_step(x_max, 6), ys = nice_step(y_max - y_min, 6);
    std::vector<double> x_ticks, y_ticks;
    for (double x = 0; x <= x_max + 1e-9; x += xs) x_ticks.push_back(x);
    for (double y = std::ceil(y_min / ys) * ys; y <= y_max + 1e-9; y += ys) y_ticks.push_back(y);
    const std::vector<std::string> x_labels = svg_tick_labels(x_ticks, xs), y_labels = svg_tick_labels(y_ticks, ys);
    // The last step label is centred on its tick, which may be at the right edge: leave it room.
    const double width = 720, height = 440, left = 70, top = 60, bottom = 50;
    const double right = std::max(20.0, svg_text_width(x_labels.back(), 12) / 2 + 4);
    auto sx = [&](double x) { return left + x / x_max * (width - left - right); };
    auto sy = [&](double y) { return top + (y_max - y) / (y_max - y_min) * (height - top - bottom); };
    std::string s;
    char buf[512];
    std::snprintf(buf, sizeof buf, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" font-family=\"sans-serif\" font-size=\"12\">\n"
                  "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n<text x=\"%g\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">",
                  width, height, width / 2);
    s += buf + svg_escaped(title) + "</text>\n";  // (not through buf: a title may be longer than it)
    for (std::size_t i = 0; i < x_ticks.size(); ++i) {
        const double x = x_ticks[i];
        std::snprintf(buf, sizeof buf, "<line x1=\"%.1f\" y1=\"%g\" x2=\"%.1f\" y2=\"%g\" stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%g\" text-anchor=\"middle\">%s</text>\n",
                      sx(x), top, sx(x), height - bottom, sx(x), height - bottom + 16, x_labels[i].c_str());
        s += buf;
    }
    for (std::size_t i = 0; i < y_ticks.size(); ++i) {
        const double y = y_ticks[i];
        std::snprintf(buf, sizeof buf, "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#ddd\"/><text x=\"%g\" y=\"%.1f\" text-anchor=\"end\">%s</text>\n",
                      left, sy(y), width - right, sy(y), left - 6, sy(y) + 4, y_labels[i].c_str());
        s += buf;
    }
    std::snprintf(buf, sizeof buf, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">environment steps</text>\n"
                  "<text x=\"18\" y=\"%g\" text-anchor=\"middle\" transform=\"rotate(-90 18 %g)\">episode return</text>\n",
                  (left + width - right) / 2, height - 12, (top + height - bottom) / 2, (top + height - bottom) / 2);
    s += buf;
    std::snprintf(buf, sizeof buf, "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#999\" stroke-dasharray=\"6 4\"/>\n",
                  left, sy(threshold), width - right, sy(threshold));
    s += buf;
    // Training episodes (sampled actions): each one light, the mean of the last 20 dark.
    std::string raw = "<polyline fill=\"none\" stroke=\"#9ecae1\" stroke-width=\"1\" points=\"";
    std::string mean = "<polyline fill=\"none\" stroke=\"#08519c\" stroke-width=\"2\" points=\"";
    double window_sum = 0;
    for (std::size_t i = 0; i < curve.size(); ++i) {
        window_sum += curve[i].episode_return - (i >= 20 ? curve[i - 20].episode_return : 0.0);
        const double avg = window_sum / double(std::min<std::size_t>(i + 1, 20));
        std::snprintf(buf, sizeof buf, "%.1f,%.1f ", sx(double(curve[i].env_steps)), sy(curve[i].episode_return));
        raw += buf;
        std::snprintf(buf, sizeof buf, "%.1f,%.1f ", sx(double(curve[i].env_steps)), sy(avg));
        mean += buf;
    }
    s += raw + "\"/>\n" + mean + "\"/>\n";
    // The periodic deterministic evaluations (the most likely action), which decide early stopping.
    std::string evals = "<polyline fill=\"none\" stroke=\"#e6550d\" stroke-width=\"2\" points=\"";
    for (const EvaluationPoint& p : result.evaluations) {
        std::snprintf(buf, sizeof buf, "%.1f,%.1f ", sx(double(p.env_steps)), sy(p.mean_return));
        evals += buf;
    }
    s += evals + "\"/>\n";
    for (const EvaluationPoint& p : result.evaluations) {
        std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"#e6550d\"/>\n", sx(double(p.env_steps)), sy(p.mean_return));
        s += buf;
    }
    // The legend, above the plot where no data can run into it: the threshold's entry is a piece of
    // its dashed line and its value.
    const char* mean_text = "training episodes: mean of last 20";
    const char* evals_text = "deterministic evaluations";
    char solved_text[48];
    std::snprintf(solved_text, sizeof solved_text, "solved: %g", threshold);
    const double evals_x = left + svg_text_width(mean_text, 12) + 20, solved_x = evals_x + svg_text_width(evals_text, 12) + 20;
    std::snprintf(buf, sizeof buf,
                  "<text x=\"%g\" y=\"%g\" fill=\"#08519c\">%s</text>\n<text x=\"%g\" y=\"%g\" fill=\"#e6550d\">%s</text>\n"
                  "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"#999\" stroke-dasharray=\"6 4\"/>"
                  "<text x=\"%g\" y=\"%g\" fill=\"#777\">%s</text>\n",
                  left, top - 12, mean_text, evals_x, top - 12, evals_text, solved_x, top - 16, solved_x + 26, top - 16,
                  solved_x + 30, top - 12, solved_text);
    return s + buf + "</svg>\n";
}

// The dashboard (--dashboard): every statistic of --stats as a small panel against environment
// steps, beside the return curve, so that one picture shows how an update went wrong (chapter 6
// reads it). Each panel scales to its own range (svg_axis: a log one where it spans more than
// 100x, said on the panel), and a dashed line marks 0 where 0 is inside it.
struct Series {
    std::vector<std::pair<double, double>> points;  // (env steps, value)
    const char* color;
};

// One panel, in its own <svg> (a viewport: what would fall outside is cut, so nothing may), with
// a dashed level line across it when `threshold` is a number (the return's solved threshold).
inline void svg_panel_with_threshold(std::string& s, double x0, double y0, double w, double h, const std::string& title,
                                     const std::vector<Series>& series, double x_max, double threshold) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Series& one : series)
        for (const auto& p : one.points)
            if (std::isfinite(p.second)) { lo = std::min(lo, p.second); hi = std::max(hi, p.second); }
    if (std::isfinite(threshold)) { lo = std::min(lo, threshold); hi = std::max(hi, threshold); }
    const SvgAxis axis = svg_axis(lo, hi);
    const double font = 10;  // the ticks' labels
    const double x_step = nice_step(x_max, 4);
    std::vector<double> x_ticks;
    for (double k = 0; k * x_step <= x_max * (1 + 1e-12); ++k) x_ticks.push_back(k * x_step);
    const std::vector<std::string> x_labels = svg_tick_labels(x_ticks, x_step);
    // Room for the widest value label on the left, for half the last step label on the right, and
    // under the steps' labels for the x axis' name.
    double widest = 0;
    for (const std::string& label : axis.labels) widest = std::max(widest, svg_text_width(label, font));
    const double left = 8 + widest + 6, top = 26, bottom = h - 30;
    const double right = w - std::max(8.0, svg_text_width(x_labels.back(), font) / 2 + 4);
    auto sx = [&](double x) { return left + x / x_max * (right - left); };
    auto sy = [&](double y) { return bottom - axis.fraction(y) * (bottom - top); };
    char buf[512];
    std::snprintf(buf, sizeof buf, "<svg x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\">\n<text x=\"8\" y=\"15\" font-weight=\"bold\">",
                  x0, y0, w, h);
    s += buf + title + "</text>\n";
    if (axis.log) {
        std::snprintf(buf, sizeof buf, "<text x=\"%g\" y=\"15\" text-anchor=\"end\" font-size=\"%g\" fill=\"#777\">log scale</text>\n", w - 8, font);
        s += buf;
    }
    std::string grid = "<path fill=\"none\" stroke=\"#eee\" d=\"";
    std::string labels = "<g font-size=\"10\" fill=\"#777\" text-anchor=\"end\">";
    for (std::size_t i = 0; i < axis.ticks.size(); ++i) {
        std::snprintf(buf, sizeof buf, "M%g %.1fH%g", left, sy(axis.ticks[i]), right);
        grid += buf;
        std::snprintf(buf, sizeof buf, "<text x=\"%g\" y=\"%.1f\">%s</text>", left - 5, sy(axis.ticks[i]) + 3.5, axis.labels[i].c_str());
        labels += buf;
    }
    labels += "</g>\n<g font-size=\"10\" fill=\"#777\" text-anchor=\"middle\">";
    for (std::size_t i = 0; i < x_ticks.size(); ++i) {
        std::snprintf(buf, sizeof buf, "M%.1f %gV%g", sx(x_ticks[i]), top, bottom);
        grid += buf;
        std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%g\">%s</text>", sx(x_ticks[i]), bottom + 12, x_labels[i].c_str());
        labels += buf;
    }
    // Every update's point is placed at the environment steps taken by its end (UpdateRecord::env_steps).
    std::snprintf(buf, sizeof buf, "<text x=\"%g\" y=\"%g\">environment steps</text>", (left + right) / 2, h - 4);
    s += grid + "\"/>\n" + labels + buf + "</g>\n";
    std::snprintf(buf, sizeof buf, "<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"none\" stroke=\"#ccc\"/>\n", left, top,
                  right - left, bottom - top);
    s += buf;
    if (!axis.log && axis.lo < 0 && axis.hi > 0) {  // the 0 tick's label names it
        std::snprintf(buf, sizeof buf, "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#777\" stroke-dasharray=\"4 3\"/>\n",
                      left, sy(0), right, sy(0));
        s += buf;
    }
    if (std::isfinite(threshold)) {
        std::snprintf(buf, sizeof buf, "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#999\" stroke-dasharray=\"6 4\"/>\n",
                      left, sy(threshold), right, sy(threshold));
        s += buf;
    }
    // A line drawn over another one where the two meet (the same step, less than a line's width
    // apart) is dashed there, so that the one beneath shows through its gaps. A stretch too short
    // to show a dash (under 6 pixels) goes on as the one before it: a file of a few polylines, not
    // one for each wiggle of a long run.
    for (std::size_t j = 0; j < series.size(); ++j) {
        const std::vector<std::pair<double, double>>& points = series[j].points;
        std::vector<char> meets(points.size(), 0);
        for (std::size_t k = 0; k < j; ++k)
            if (series[k].points.size() == points.size())
                for (std::size_t i = 0; i < points.size(); ++i) {
                    const auto& below = series[k].points[i];
                    if (below.first == points[i].first && std::isfinite(below.second) && std::isfinite(points[i].second) &&
                        std::abs(sy(below.second) - sy(points[i].second)) < 1.5)
                        meets[i] = 1;
                }
        std::string run, last;  // the points of the current run, and its last one
        bool dashed = false;
        std::size_t previous = points.size(), segments = 0;
        double run_x = 0;  // where the current run starts
        auto emit = [&] {
            s += std::string("<polyline fill=\"none\" stroke=\"") + series[j].color + "\" stroke-width=\"1.5\"" +
                 (dashed ? " stroke-dasharray=\"4 3\"" : "") + " points=\"" + run + "\"/>\n";
        };
        for (std::size_t i = 0; i < points.size(); ++i) {
            if (!std::isfinite(points[i].second)) continue;
            std::snprintf(buf, sizeof buf, "%.1f,%.1f ", sx(points[i].first), sy(points[i].second));
            if (previous != points.size()) {
                const bool segment_dashed = meets[previous] && meets[i];
                if (segments == 0) {
                    dashed = segment_dashed;
                } else if (segment_dashed != dashed && sx(points[previous].first) - run_x >= 6) {
                    emit();  // and a new run, from where the last one ends
                    run = last;
                    run_x = sx(points[previous].first);
                    dashed = segment_dashed;
                }
                ++segments;
            }
            if (previous == points.size()) run_x = sx(points[i].first);
            run += buf;
            last = buf;
            previous = i;
        }
        emit();
    }
    s += "</svg>\n";
}

inline void svg_panel(std::string& s, double x0, double y0, double w, double h, const std::string& title,
                      const std::vector<Series>& series, double x_max) {
    svg_panel_with_threshold(s, x0, y0, w, h, title, series, x_max, std::numeric_limits<double>::quiet_NaN());
}

std::string svg_dashboard(const TrainResult& result, double threshold, bool gaussian, double max_grad_norm, const std::string& title) {
    const double panel_w = 320, panel_h = 184;
    const int columns = 3;
    double x_max = 1;
    for (const CurvePoint& p : result.curve) x_max = std::max(x_max, double(p.env_steps));
    for (const UpdateRecord& u : result.update_log) x_max = std::max(x_max, double(u.env_steps));
    auto of = [&](auto field) {
        std::vector<std::pair<double, double>> points;
        for (const UpdateRecord& u : result.update_log) points.emplace_back(double(u.env_steps), field(u));
        return points;
    };
    // The return curve: training episodes (mean of the last 20) and the periodic evaluations.
    Series training{{}, "#08519c"}, evaluations{{}, "#e6550d"};
    double window_sum = 0;
    for (std::size_t i = 0; i < result.curve.size(); ++i) {
        window_sum += result.curve[i].episode_return - (i >= 20 ? result.curve[i - 20].episode_return : 0.0);
        training.points.emplace_back(double(result.curve[i].env_steps), window_sum / double(std::min<std::size_t>(i + 1, 20)));
    }
    for (const EvaluationPoint& p : result.evaluations) evaluations.points.emplace_back(double(p.env_steps), p.mean_return);
    // A title names each line in the line's colour.
    auto in = [](const char* color, const std::string& text) { return std::string("<tspan fill=\"") + color + "\">" + text + "</tspan>"; };
    char solved[48];
    std::snprintf(solved, sizeof solved, "solved: %g", threshold);
    const std::string return_title = "return <tspan font-weight=\"normal\">" + in("#08519c", "training") + " " +
                                     in("#e6550d", "evaluations") + " " + in("#777", solved) + "</tspan>";
    std::vector<std::pair<std::string, std::vector<Series>>> panels{
        {return_title, {training, evaluations}},
        {"pg_loss", {{of([](const UpdateRecord& u) { return u.stats.pg_loss; }), "#08519c"}}},
        {"v_loss", {{of([](const UpdateRecord& u) { return u.stats.v_loss; }), "#08519c"}}},
        {"entropy", {{of([](const UpdateRecord& u) { return u.stats.entropy; }), "#08519c"}}},
        // Two panels: approx_kl is never negative, so it may take a log axis; old_approx_kl can be.
        {"approx_kl", {{of([](const UpdateRecord& u) { return u.stats.approx_kl; }), "#08519c"}}},
        {"old_approx_kl", {{of([](const UpdateRecord& u) { return u.stats.old_approx_kl; }), "#08519c"}}},
        {"clipfrac", {{of([](const UpdateRecord& u) { return u.stats.clipfrac; }), "#08519c"}}},
        {"explained_variance", {{of([](const UpdateRecord& u) { return u.explained_variance; }), "#08519c"}}},
        // The norm before clipping; max_grad_norm 0 does not clip (clip_gradients).
        {max_grad_norm > 0 ? "grad_norm (before clipping)" : "grad_norm (no clipping)", {{of([](const UpdateRecord& u) { return u.grad_norm; }), "#08519c"}}},
        {"learning rate: " + in("#08519c", "actor") + ", " + in("#999", "critic"),
         {{of([](const UpdateRecord& u) { return u.learning_rate_critic; }), "#bbb"},
          {of([](const UpdateRecord& u) { return u.learning_rate_actor; }), "#08519c"}}},
        {in("#08519c", "mean value") + ", " + in("#999", "mean return"),
         {{of([](const UpdateRecord& u) { return u.mean_return; }), "#bbb"}, {of([](const UpdateRecord& u) { return u.mean_value; }), "#08519c"}}},
    };
    if (gaussian) panels.push_back({"policy std", {{of([](const UpdateRecord& u) { return u.policy_std; }), "#08519c"}}});
    const int rows = (int(panels.size()) + columns - 1) / columns;
    const double width = columns * panel_w, height = 40 + rows * panel_h;
    char buf[512];
    std::snprintf(buf, sizeof buf, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" font-family=\"sans-serif\" font-size=\"11\">\n"
                  "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n<text x=\"%g\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">",
                  width, height, width / 2);
    std::string s = buf + svg_escaped(title) + ": every update, against environment steps</text>\n";
    for (std::size_t k = 0; k < panels.size(); ++k) {
        const double x0 = double(k % columns) * panel_w, y0 = 40 + double(k / columns) * panel_h;
        if (k == 0)
            svg_panel_with_threshold(s, x0, y0, panel_w, panel_h, panels[k].first, panels[k].second, x_max, threshold);
        else
            svg_panel(s, x0, y0, panel_w, panel_h, panels[k].first, panels[k].second, x_max);
    }
    return s + "</svg>\n";
}
#endif

// ---- 2.1 Watching the agent: one episode as an animated SVG (--replay) ------------------------
// --render draws the first evaluation episode in the terminal; --replay writes the same episode to
// a file that plays in a browser. The animation is SMIL, the one built into SVG: a group holds an
// <animateTransform> listing one transform per step (values="a;b;c;..."), the moment each one
// starts as a fraction of the whole (keyTimes="0;0.002;..."), and the whole's duration (dur).
// calcMode="discrete" jumps from one value to the next with nothing in between, so the picture
// shows exactly the states the episode went through, each for the environment's time step: it
// plays at real time. repeatCount="indefinite" loops it. No script: an SVG shown as an image
// (<img>, or a README on GitHub) never runs one, but it does play SMIL.
//
// The environment draws itself (section 11): svg_scene() is the picture, svg_pose() the number
// that moves each part in the current state. The step counter and the return are text lines, one
// per step, stacked in a strip that the same kind of animation slides past a small window.

// The episode as plain numbers: each step's pose and return so far (what svg_replay draws).
struct ReplayFrames {
    SvgScene scene;
    double seconds_per_step = 0;
    std::vector<std::vector<double>> poses;
    std::vector<double> returns;
};

template <class Env>
ReplayFrames replay_frames(const PlayedEpisode<Env>& episode) {
    ReplayFrames frames{Env::svg_scene(), Env::seconds_per_step, {}, episode.returns};
    for (const Env& env : episode.after_step) frames.poses.push_back(env.svg_pose());
    return frames;
}

std::string svg_replay(const ReplayFrames& episode, const std::string& title);
#ifdef PPO_TOOLS_IMPLEMENTATION
std::string svg_replay(const ReplayFrames& episode, const std::string& title) {
    const SvgScene& scene = episode.scene;
    const std::size_t frames = episode.poses.size();  // evaluate plays at least one step
    const std::vector<std::vector<double>>& poses = episode.poses;
    char buf[256];
    // Every animation has the same moments: frame i starts at i / frames of the duration.
    std::string key_times;
    for (std::size_t i = 0; i < frames; ++i) {
        std::snprintf(buf, sizeof buf, "%s%.6g", i ? ";" : "", double(i) / double(frames));
        key_times += buf;
    }
    std::snprintf(buf, sizeof buf, "%.6g", double(frames) * episode.seconds_per_step);
    const std::string timing = std::string(" dur='") + buf + "s' repeatCount='indefinite' calcMode='discrete' keyTimes='" + key_times + "'";
    // A group whose transform is values[0] (what a viewer without SMIL shows), animated through all.
    auto moving_group = [&](const std::string& id, const std::string& type, const std::vector<std::string>& values) {
        std::string joined;
        for (const std::string& v : values) joined += (joined.empty() ? "" : ";") + v;
        return "<g id='" + id + "' transform='" + type + "(" + values[0] + ")'><animateTransform attributeName='transform' type='" +
               type + "'" + timing + " values='" + joined + "'/>";
    };

    std::string s;
    std::snprintf(buf, sizeof buf, "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' font-family='sans-serif' font-size='13'>\n"
                  "<rect width='100%%' height='100%%' fill='white'/>\n", scene.width, scene.height);
    s += buf;
    s += scene.still;
    int open = 0;  // parts whose groups are still open (a part rides on the one before it)
    for (std::size_t p = 0; p < scene.parts.size(); ++p) {
        const SvgPart& part = scene.parts[p];
        if (!part.rides_on_previous)
            for (; open > 0; --open) s += "</g></g>\n";
        std::vector<std::string> values;
        for (const std::vector<double>& pose : poses) {
            std::snprintf(buf, sizeof buf, "%.2f", p < pose.size() ? pose[p] : 0.0);
            values.push_back(buf);
        }
        std::snprintf(buf, sizeof buf, "<g transform='translate(%g,%g)'>", part.x, part.y);
        s += buf + moving_group(part.name, part.type, values) + part.shapes + "\n";
        ++open;
    }
    for (; open > 0; --open) s += "</g></g>\n";

    // The title, then the strip of step counters: line i at 18 i pixels below the window, slid up
    // by 18 i pixels during frame i.
    s += "<text x='10' y='20' font-size='14'>" + svg_escaped(title) + "</text>\n";  // (not through buf: it may be long)
    std::snprintf(buf, sizeof buf, "<clipPath id='window'><rect x='0' y='26' width='%d' height='20'/></clipPath>\n<g clip-path='url(#window)'>",
                  scene.width);
    s += buf;
    std::vector<std::string> offsets;
    for (std::size_t i = 0; i < frames; ++i) offsets.push_back("0 " + std::to_string(-18 * long(i)));
    s += moving_group("labels", "translate", offsets) + "\n";
    for (std::size_t i = 0; i < frames; ++i) {
        std::snprintf(buf, sizeof buf, "<text x='10' y='%ld'>step %zu, return %.1f</text>\n", 41 + 18 * long(i), i + 1, episode.returns[i]);
        s += buf;
    }
    return s + "</g></g>\n</svg>\n";
}
#endif

// ---- 2.2 One sample's graph: its loss as the tape holds it (--graph) ------------------------------
// micrograd draws its graph with graphviz (draw_dot); we draw ours ourselves, the real one: one
// sample's PPO loss, built as training builds it and backpropagated from that sample's loss alone
// (seed 1; training seeds each sample with 1/B, so its gradients are these divided by B). Every
// node of the sample is a box with its op, value and gradient, from the observation at the top to
// the loss at the bottom; a layer is one box, as it is one record. The networks' layers go on the
// tape here (the plain version, LossSettings::batched_layers false): the same bits as training's
// minibatch passes, which keep only the outputs. A box whose gradient is exactly 0 is grey: nothing
// flows back through it (a clipped ratio, the max's losing branch). Arrows run as the values do,
// from input to consumer; a legend names every fill.

// What the picture needs besides the tape: where the parameters are, and what the sample was.
struct GraphFacts {
    int own_offset = 0, num_own_params = 0, critic_offset = 0;  // the model's layout (section 5)
    int obs_dim = 0, action_size = 0;
    bool discrete = true;
    double action = 0;    // a categorical action: the index that picks its log-probability
    int minibatch_size = 0;
    double clip_range = 0.2;
    std::string title;    // "PPO on CartPole-v1, seed 1"
    std::string where;    // "update 1, epoch 1, minibatch 1 of 4, sample 1 of 128 (rollout row 377)"
};

// The SVG of the tape's nodes after its mark, which hold one sample's loss `s`, backpropagated.
std::string svg_sample_graph(const Tape& tape, const SampleLoss& s, const GraphFacts& facts);

// Sample k of the minibatch (k from 0), on the model's tape: builds its loss with the layers on the
// tape, backpropagates it with seed 1 and draws it. With `clipped_only`, draws nothing and returns
// an empty string unless the policy loss took its clipped term (-A clip(r) above -A r: no gradient
// reaches the ratio through the policy loss). The tape and the gradients are left as they were.
template <class Model>
std::string draw_sample_graph(Model& model, const Minibatch& batch, const LossSettings& settings, int k, bool clipped_only,
                              GraphFacts facts) {
    Tape& tape = model.tape;
    std::vector<double> kept_grads(model.grads(), model.grads() + Model::num_params);
    tape.rewind();
    const SampleLoss s = sample_loss_naive(model, batch, k, settings, advantage_scale(batch, settings));
    std::string svg;
    if (!clipped_only || s.clipped.value() > s.unclipped.value()) {
        tape.backward(s.loss, 1.0);
        facts.action = batch.actions[batch.indices[k] * Model::action_size];
        svg = svg_sample_graph(tape, s, facts);
    }
    std::copy(kept_grads.begin(), kept_grads.end(), model.grads());
    tape.rewind();  // as loss_and_gradients leaves it: the parameters alone
    return svg;
}

#ifdef PPO_TOOLS_IMPLEMENTATION
namespace graph_picture {
struct Box {
    int first = 0, span = 1;       // the tape nodes it stands for; span 0: not a node (a parameter, the action)
    std::string kind;              // "node", "layer", "input", "parameter", "action"
    std::string name, op;          // what it is (may be empty) and what made it
    std::vector<std::string> lines;  // the text under the first line
    std::vector<int> inputs;       // boxes
    int rank = 0;
    double x = 0, y = 0, width = 150, height = 0, key = 0;
    bool no_gradient = false;
};

inline const char* op_name(Op op) {
    switch (op) {
        case Op::Leaf: return "leaf";
        case Op::Constant: return "constant";
        case Op::Add: return "a + b";
        case Op::Sub: return "a - b";
        case Op::Mul: return "a * b";
        case Op::Div: return "a / b";
        case Op::Neg: return "neg";
        case Op::Exp: return "exp";
        case Op::Log: return "log";
        case Op::Tanh: return "tanh";
        case Op::Relu: return "relu";
        case Op::Square: return "square";
        case Op::Max: return "max";
        case Op::Min: return "min";
        case Op::Clamp: return "clamp";
        case Op::Dot: return "dot";
        case Op::LogSumExp: return "logsumexp";
        case Op::Layer: return "layer";
    }
    return "?";
}

// A box's lines of text: its name in bold, what made it (unless that is its name, as for a
// constant), then its values and gradients. The box's height and its drawing both count these.
inline std::vector<std::string> text_lines(const Box& b) {
    std::vector<std::string> text;
    if (!b.name.empty()) text.push_back("<tspan font-weight='bold'>" + svg_escaped(b.name) + "</tspan>");
    if (b.op != b.name) text.push_back(svg_escaped(b.op));
    for (const std::string& line : b.lines) text.push_back(svg_escaped(line));
    return text;
}

inline std::string number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}
// Every value of a box, exactly (the tests read them back): space-separated, %.17g.
inline std::string exact(const double* v, int n) {
    std::string s;
    char buf[32];
    for (int i = 0; i < n; ++i) {
        std::snprintf(buf, sizeof buf, "%s%.17g", i ? " " : "", v[i]);
        s += buf;
    }
    return s;
}
// A box's values in one line: all of them when there are few, else their count and range.
inline std::string summary(const char* what, const double* v, int n) {
    if (n <= 3) {
        std::string s = what;
        for (int i = 0; i < n; ++i) s += (i ? ", " : " ") + number(v[i]);
        return s;
    }
    const double lo = *std::min_element(v, v + n), hi = *std::max_element(v, v + n);
    return std::string(what) + "s: " + std::to_string(n) + " in [" + number(lo) + ", " + number(hi) + "]";
}
}  // namespace graph_picture

std::string svg_sample_graph(const Tape& tape, const SampleLoss& s, const GraphFacts& facts) {
    using graph_picture::Box;
    const int mark = tape.mark(), end = tape.size();
    std::vector<Box> boxes;
    std::vector<int> box_of(std::size_t(end), -1);  // a node's box
    // The boxes, in the tape's order (so every box's inputs come before it).
    std::vector<int> layer_at(std::size_t(end), -1);  // a node covered by a layer: the layer's record
    for (int i = mark; i < end; ++i)
        if (tape.record(i).op == Op::Layer)
            for (int j = i - tape.record(i).span + 1; j <= i; ++j) layer_at[std::size_t(j)] = i;
    std::vector<std::pair<int, std::string>> names{
        {s.policy.log_prob.index, facts.discrete ? "log-prob of action " + graph_picture::number(facts.action) : "log-prob of the action"},
        {s.policy.entropy.index, "entropy"}, {s.old_log_prob.index, "old log-prob"}, {s.log_ratio.index, "log-ratio"},
        {s.ratio.index, "ratio"}, {s.advantage.index, "advantage (normalized)"}, {s.unclipped.index, "unclipped: -A r"},
        {s.clipped.index, "clipped: -A clamp(r)"}, {s.pg_loss.index, "policy loss"}, {s.returns.index, "return"},
        {s.v_loss.index, "value loss"}, {s.loss.index, "loss"}};
    // The value loss's branches, as the policy loss's: each square and the difference it squares
    // (a square's input, its record's a), and with the clipped value loss the clamp's input.
    const int value_error = tape.record(s.unclipped_squared_error.index).a;
    if (s.old_value.tape) {
        const int clamped = tape.record(s.clipped_value.index).a, clipped_error = tape.record(s.clipped_squared_error.index).a;
        names.insert(names.end(), {{s.old_value.index, "old value"}, {tape.record(clamped).a, "value - old value"},
                                   {s.clipped_value.index, "clipped value"}, {clipped_error, "clipped value - return"},
                                   {s.clipped_squared_error.index, "clipped: (clipped value - return)^2"},
                                   {s.unclipped_squared_error.index, "unclipped: (value - return)^2"},
                                   {s.squared_error.index, "larger squared error"}, {value_error, "value - return"}});
    } else {
        names.insert(names.end(), {{s.squared_error.index, "squared error"}, {value_error, "value - return"}});
    }
    auto name_of = [&](int i) -> std::string {
        for (const auto& n : names) if (n.first == i) return n.second;
        return "";
    };
    int actor_layers = 0, critic_layers = 0;
    for (int i = mark; i < end;) {
        Box b;
        b.first = i;
        const Node& n = tape.record(i);
        if (i == s.first_observation || i == s.policy.first_action) {
            b.kind = "input";
            b.span = i == s.first_observation ? facts.obs_dim : facts.action_size;
            b.name = i == s.first_observation ? "observation" : "action";
            b.op = "input";
        } else if (layer_at[std::size_t(i)] >= 0) {
            const int at = layer_at[std::size_t(i)];
            const Node& layer = tape.record(at);
            const bool actor = layer.a < facts.critic_offset;
            const int number = actor ? ++actor_layers : ++critic_layers;
            b.kind = "layer";
            b.span = layer.span;
            b.width = 190;
            b.name = std::string(actor ? "actor" : "critic") + " layer " + std::to_string(number);
            if (at - layer.span + 1 == s.actor_out) b.name += facts.discrete ? ": logits" : ": mean";
            if (at == s.critic_out) b.name += ": value V(s)";
            b.op = "layer " + std::to_string(layer.count) + " -> " + std::to_string(layer.span) + ", " + activation_name(layer.activation);
            b.lines.push_back("W " + std::to_string(layer.count) + "x" + std::to_string(layer.span) + ", b " + std::to_string(layer.span));
        } else {
            b.kind = n.op == Op::Constant ? "input" : "node";
            b.name = name_of(i);
            b.op = graph_picture::op_name(n.op);
            if (b.name.empty() && n.op == Op::Constant) b.name = "constant";  // its op line is then left out
        }
        const double* v = tape.values() + i;
        const double* g = tape.grads() + i;
        b.lines.push_back(graph_picture::summary("value", v, b.span));
        // The first layer computes no gradient for its inputs (section 2.3): the observation's is
        // not 0, it is not computed.
        b.lines.push_back(i == s.first_observation ? "grads: not computed (no parameter needs them)" : graph_picture::summary("grad", g, b.span));
        b.no_gradient = std::all_of(g, g + b.span, [](double x) { return x == 0.0; });
        for (int j = i; j < i + b.span; ++j) box_of[std::size_t(j)] = int(boxes.size());
        boxes.push_back(b);
        i += b.span;
    }
    // Each box's inputs: the nodes its record reads (a layer: its inputs; its weights are in its box).
    std::vector<int> parameter_box(std::size_t(mark), -1);
    auto input = [&](Box& b, int node) {
        int from;
        if (node < mark) {  // a parameter read directly (a Gaussian's log_std)
            if (parameter_box[std::size_t(node)] < 0) {
                Box p;
                p.first = node;
                p.span = 0;
                p.kind = "parameter";
                const int own = node - facts.own_offset;
                p.name = own >= 0 && own < facts.num_own_params ? "log_std[" + std::to_string(own) + "]" : "parameter " + std::to_string(node);
                p.op = "parameter";
                p.lines = {graph_picture::summary("value", tape.values() + node, 1)};  // its gradient sums every sample's: not drawn
                parameter_box[std::size_t(node)] = int(boxes.size());
                boxes.push_back(p);
            }
            from = parameter_box[std::size_t(node)];
        } else {
            from = box_of[std::size_t(node)];
        }
        if (std::find(b.inputs.begin(), b.inputs.end(), from) == b.inputs.end()) b.inputs.push_back(from);
    };
    const std::size_t tape_boxes = boxes.size();
    for (std::size_t bi = 0; bi < tape_boxes; ++bi) {
        if (boxes[bi].kind == "input") continue;
        const int last = boxes[bi].first + boxes[bi].span - 1;
        const Node& n = tape.record(last);
        std::vector<int> reads;
        switch (n.op) {
            case Op::Add: case Op::Sub: case Op::Mul: case Op::Div: case Op::Max: case Op::Min: reads = {n.a, n.b}; break;
            case Op::Clamp: reads = {n.a, n.b, n.c}; break;
            case Op::Dot:
                for (int j = 0; j < n.count; ++j) reads.push_back(n.a + j);
                for (int j = 0; j < n.count; ++j) reads.push_back(n.b + j);
                if (n.c >= 0) reads.push_back(n.c);
                break;
            case Op::LogSumExp: for (int j = 0; j < n.count; ++j) reads.push_back(n.a + j); break;
            case Op::Layer: for (int j = 0; j < n.count; ++j) reads.push_back(n.b + j); break;
            case Op::Leaf: case Op::Constant: break;
            default: reads = {n.a}; break;  // the ops of one input
        }
        for (int node : reads) input(boxes[bi], node);
    }
    if (facts.discrete) {  // the action is no node: it picks which log-probability is the log-prob
        Box a;
        a.first = -1;
        a.span = 0;
        a.kind = "action";
        a.name = "action";
        a.op = "input, picks";
        a.lines = {"value " + graph_picture::number(facts.action), "(an index: no gradient)"};
        a.no_gradient = true;
        const int action_box = int(boxes.size());
        boxes.push_back(a);
        boxes[std::size_t(box_of[std::size_t(s.policy.log_prob.index)])].inputs.push_back(action_box);
    }

    // Rows: a box one below its lowest input; a box with no inputs just above the highest of its consumers.
    const int count = int(boxes.size());
    std::vector<std::vector<int>> consumers(boxes.size());
    for (int b = 0; b < count; ++b)
        for (int from : boxes[b].inputs) consumers[std::size_t(from)].push_back(b);
    // (Boxes are made in the tape's order, so a box's inputs that are not leaves come before it.)
    for (Box& b : boxes)
        for (int from : b.inputs) b.rank = std::max(b.rank, boxes[std::size_t(from)].rank + 1);
    for (int b = 0; b < count; ++b) {
        if (!boxes[b].inputs.empty() || consumers[std::size_t(b)].empty()) continue;
        int lowest = 1 << 30;
        for (int c : consumers[std::size_t(b)]) lowest = std::min(lowest, boxes[c].rank);
        boxes[b].rank = lowest - 1;
    }
    int rows = 0;
    for (const Box& b : boxes) rows = std::max(rows, b.rank + 1);
    std::vector<std::vector<int>> row(static_cast<std::size_t>(rows));
    for (int b = 0; b < count; ++b) row[std::size_t(boxes[b].rank)].push_back(b);

    // Within a row, each box near the mean place of the boxes it joins (a few sweeps, as a
    // layered graph drawing does), then the row packed and centred.
    const double gap = 16, row_gap = 34, margin = 20;
    double widest = 0;
    auto place_row = [&](std::vector<int>& r) {
        double w = -gap;
        for (int b : r) w += boxes[b].width + gap;
        widest = std::max(widest, w);
        double x = -w / 2;
        for (int b : r) {
            boxes[b].x = x + boxes[b].width / 2;
            x += boxes[b].width + gap;
        }
    };
    for (Box& b : boxes) {  // wide enough for its text (a bound: no line runs out of its box)
        double widest_line = std::max(svg_text_width(b.name, 11.0), svg_text_width(b.op, 11.0));
        for (const std::string& line : b.lines) widest_line = std::max(widest_line, svg_text_width(line, 11.0));
        b.width = std::max(b.width, std::ceil(widest_line) + 12);
    }
    for (auto& r : row) place_row(r);
    for (int sweep = 0; sweep < 6; ++sweep) {
        for (auto& r : row) {
            for (int b : r) {
                double sum = 0;
                int n = 0;
                for (int from : boxes[b].inputs) { sum += boxes[from].x; ++n; }
                for (int c : consumers[std::size_t(b)]) { sum += boxes[c].x; ++n; }
                boxes[b].key = n ? sum / n : boxes[b].x;
            }
            std::stable_sort(r.begin(), r.end(), [&](int x, int y) { return boxes[x].key < boxes[y].key; });
            place_row(r);
        }
    }
    const double width = std::max(widest + 2 * margin, 760.0), centre = width / 2;

    // The legend, under the caption: every fill a box can have, and the two kinds of arrow. Its
    // entries run on in rows as wide as the picture.
    struct LegendEntry { const char *fill, *stroke, *dash, *text; bool arrow; };
    const LegendEntry legend[] = {
        {"#ffffff", "#334", "", "an op (bold border: a node the formulas name)", false},
        {"#e3eefa", "#334", "", "a network layer", false},
        {"#fff6d5", "#334", "", "an input or a constant", false},
        {"#efe3f7", "#334", "", "a parameter read directly", false},
        {"#f0f0f0", "#999", "3 2", "grey, dashed: no gradient reaches it", false},
        {"", "#667", "", "a value, into the op that reads it", true},
        {"", "#888", "4 3", "the action picks a log-probability", true}};
    std::string legend_svg = "<g id='legend'>";
    double legend_x = 12, legend_y = 108;
    char buf[512];
    for (const LegendEntry& e : legend) {
        const double entry_width = 22 + 5 + svg_text_width(e.text, 11.0);
        if (legend_x > 12 && legend_x + entry_width > width - 12) { legend_x = 12; legend_y += 17; }
        const std::string dash = *e.dash ? std::string(" stroke-dasharray='") + e.dash + "'" : "";
        if (e.arrow)
            std::snprintf(buf, sizeof buf, "<path d='M%.1f,%.1fH%.1f' stroke='%s' stroke-width='1.2'%s marker-end='url(#%s)'/>", legend_x,
                          legend_y - 4, legend_x + 22, e.stroke, dash.c_str(), *e.dash ? "arrow-picks" : "arrow");
        else
            std::snprintf(buf, sizeof buf, "<rect x='%.1f' y='%.1f' width='22' height='12' rx='3' fill='%s' stroke='%s'%s/>", legend_x,
                          legend_y - 10, e.fill, e.stroke, dash.c_str());
        legend_svg += buf;
        std::snprintf(buf, sizeof buf, "<text x='%.1f' y='%.1f'>", legend_x + 27, legend_y);
        legend_svg += buf + svg_escaped(e.text) + "</text>";
        legend_x += entry_width + 18;
    }
    legend_svg += "</g>\n";

    double y = legend_y + 20;
    for (auto& r : row) {
        double tallest = 0;
        for (int b : r) {
            boxes[b].height = 8.0 + 13.0 * double(graph_picture::text_lines(boxes[b]).size());  // the last line's descent inside
            tallest = std::max(tallest, boxes[b].height);
        }
        for (int b : r) boxes[b].y = y;
        y += tallest + row_gap;
    }
    const double height = y - row_gap + margin;

    // The picture: the arrowheads' shapes, the edges (under the boxes), the boxes, then the title,
    // the caption and the legend. An edge runs from the bottom of the box that made a value to the
    // top of the box that reads it, where its arrowhead is (marker-end, turned along the path).
    std::string svg;
    std::snprintf(buf, sizeof buf,
                  "<svg xmlns='http://www.w3.org/2000/svg' width='%.0f' height='%.0f' font-family='sans-serif' font-size='11'>\n"
                  "<rect width='100%%' height='100%%' fill='white'/>\n<defs>", width, height);
    svg += buf;
    for (const auto& [id, colour] : {std::pair<const char*, const char*>{"arrow", "#667"}, {"arrow-picks", "#888"}}) {
        std::snprintf(buf, sizeof buf, "<marker id='%s' viewBox='0 0 10 10' refX='10' refY='5' markerWidth='6' markerHeight='6' orient='auto'>"
                      "<path d='M0,0L10,5L0,10z' fill='%s'/></marker>", id, colour);
        svg += buf;
    }
    svg += "</defs>\n";
    for (int b = 0; b < count; ++b) {
        const Box& to = boxes[b];
        for (std::size_t k = 0; k < to.inputs.size(); ++k) {
            const Box& from = boxes[to.inputs[k]];
            const double x1 = centre + from.x, y1 = from.y + from.height;
            const double x2 = centre + to.x + (double(k) - 0.5 * double(to.inputs.size() - 1)) * std::min(24.0, to.width / double(to.inputs.size() + 1));
            const double y2 = to.y, mid = 0.5 * (y1 + y2);
            const bool picks = from.kind == "action";
            std::snprintf(buf, sizeof buf, "<path d='M%.1f,%.1f C%.1f,%.1f %.1f,%.1f %.1f,%.1f' fill='none' stroke='%s' stroke-width='1.2'%s marker-end='url(#%s)'/>\n",
                          x1, y1, x1, mid, x2, mid, x2, y2, picks ? "#888" : "#667", picks ? " stroke-dasharray='4 3'" : "",
                          picks ? "arrow-picks" : "arrow");
            svg += buf;
        }
    }
    for (const Box& b : boxes) {
        const char* fill = b.no_gradient && b.kind != "action" ? "#f0f0f0"
                           : b.kind == "layer"     ? "#e3eefa"
                           : b.kind == "input" || b.kind == "action" ? "#fff6d5"
                           : b.kind == "parameter" ? "#efe3f7"
                                                   : "#ffffff";
        const bool named = !b.name.empty() && b.kind == "node";
        std::snprintf(buf, sizeof buf, "<g class='%s' data-first='%d' data-span='%d' data-op='%s'", b.kind.c_str(), b.first, b.span,
                      svg_escaped(b.op).c_str());
        svg += buf;
        if (b.span > 0)
            svg += " data-value='" + graph_picture::exact(tape.values() + b.first, b.span) + "' data-grad='" +
                   graph_picture::exact(tape.grads() + b.first, b.span) + "'";
        svg += ">\n";
        std::snprintf(buf, sizeof buf, "<rect x='%.1f' y='%.1f' width='%.0f' height='%.0f' rx='5' fill='%s' stroke='%s' stroke-width='%s'%s/>\n",
                      centre + b.x - b.width / 2, b.y, b.width, b.height, fill, b.no_gradient ? "#999" : "#334",
                      named ? "2" : "1", b.no_gradient ? " stroke-dasharray='3 2'" : "");
        svg += buf;
        const std::vector<std::string> text = graph_picture::text_lines(b);
        for (std::size_t l = 0; l < text.size(); ++l) {
            std::snprintf(buf, sizeof buf, "<text x='%.1f' y='%.1f' text-anchor='middle' fill='%s'>", centre + b.x,
                          b.y + 15 + 13 * double(l), b.no_gradient && b.kind != "action" ? "#777" : "#111");
            svg += buf + text[l] + "</text>\n";
        }
        svg += "</g>\n";
    }
    int nodes = 0;
    for (const Box& b : boxes) nodes += b.span;
    svg += "<text x='12' y='22' font-size='15' font-weight='bold'>" + svg_escaped(facts.title + ": one sample's loss, as the tape holds it") + "</text>\n";
    svg += "<text x='12' y='40' font-size='12'>" + svg_escaped(facts.where) + "</text>\n";
    // Which term the policy loss took, and so where its gradient goes.
    const double r = s.ratio.value(), lo = 1.0 - facts.clip_range, hi = 1.0 + facts.clip_range;
    std::string taken = "ratio r = " + graph_picture::number(r) + ", clip range [" + graph_picture::number(lo) + ", " + graph_picture::number(hi) + "]: ";
    if (s.clipped.value() > s.unclipped.value())
        taken += "clipped. The policy loss took -A clamp(r), which is flat here: no gradient reaches the ratio through it.";
    else if (s.clipped.value() == s.unclipped.value())
        taken += r >= lo && r <= hi ? "not clipped. The two terms are equal; max splits its gradient between them, and both halves reach r."
                                    : "clipped, but both terms are equal (the advantage is 0).";
    else
        taken += "outside the range, but the policy loss took -A r (the advantage pulls r back): the gradient reaches r.";
    svg += "<text x='12' y='57' font-size='12'>" + svg_escaped(taken) + "</text>\n";
    std::snprintf(buf, sizeof buf,
                  "<text x='12' y='74' font-size='12'>%d nodes on the tape (a layer is one box for all its outputs). Each box: what it is, what made it, its value, "
                  "and its gradient d loss / d it,</text>\n<text x='12' y='90' font-size='12'>for this sample's loss alone (training seeds "
                  "each sample with 1/%d, so there every gradient is this one / %d).</text>\n",
                  nodes, facts.minibatch_size, facts.minibatch_size);
    svg += buf + legend_svg;
    return svg + "</svg>\n";
}
#endif

// ---- 2.3 Taking the policy away: the trained actor as a C header (--export) -----------------------
// RLtools writes a trained actor as source for a microcontroller; --export does the same: one
// header that compiles as C99 and as C++ with no other file, holding the actor's weights as hex
// literals (the same bits), the observation statistics frozen into it, the activation, and
//     static inline void ppo_policy_act(const double *observation, double *action)
// from a raw observation to the action the evaluation takes: the most likely one (its index in
// action[0]), or the Gaussian's mean, clipped or stretched to the bounds as in training. Every sum
// is added in the order ppo.hpp's layer_forward adds it, and tanh is appendix D's, step for step,
// so the action is the agent's to the last bit (tests/export_test.cpp checks it, built with gcc
// -std=c99 and g++). Like ppo.hpp it must be compiled without fused multiply-adds: ISO modes
// (-std=c99, -std=c++17) are; GNU modes on a CPU with FMA need -ffp-contract=off.

// What the header is made of, as plain values (the template below fills it from an agent).
struct PolicyExport {
    std::string made_by;             // its first lines: what made it
    int obs_dim = 0, action_size = 0;
    bool discrete = true;
    std::vector<int> widths;         // the actor's, input to output
    Activation activation = Activation::Relu;
    std::vector<double> params;      // the actor's: per layer W[in][out], then b[out]
    bool normalize = false;          // the observation statistics, frozen: (x - mean) / std, clipped
    std::vector<double> obs_mean, obs_std;
    double obs_clip = 0;
    bool scale_actions = false;      // a Gaussian's: stretched from [-1, 1], or clipped, to the bounds
    double action_low = 0, action_high = 0;
};
std::string policy_header(const PolicyExport& p);

template <class S>
PolicyExport policy_export(const Agent<S>& agent, const std::string& made_by) {
    using Model = typename S::Model;
    using Actor = typename Model::Actor;
    PolicyExport p;
    p.made_by = made_by;
    p.obs_dim = Model::obs_dim;
    p.action_size = Model::Policy::actor_outputs;  // the number of actions, or the action's dimension
    p.discrete = Model::Policy::discrete;
    p.widths.assign(Actor::widths.begin(), Actor::widths.end());
    p.activation = Actor::activation;
    p.params.assign(agent.model.params() + Model::actor_offset, agent.model.params() + Model::actor_offset + Actor::num_params);
    p.normalize = agent.hyper.normalize_observations;
    for (int i = 0; i < Model::obs_dim; ++i) {
        p.obs_mean.push_back(agent.obs_stats.mean[i]);
        p.obs_std.push_back(std::sqrt(agent.obs_stats.var[i] + 1e-8));  // as Agent::prepare divides
    }
    p.obs_clip = agent.hyper.obs_clip;
    if constexpr (!Model::Policy::discrete) {
        p.scale_actions = agent.hyper.scale_actions;
        p.action_low = S::Env::action_low;
        p.action_high = S::Env::action_high;
    }
    return p;
}

#ifdef PPO_TOOLS_IMPLEMENTATION
namespace policy_text {
std::string hex(double v) {  // a C99 hex literal: the same bits
    char buf[40];
    std::snprintf(buf, sizeof buf, "%a", v);
    return buf;
}
std::string list(const double* v, std::size_t n) {
    std::string s;
    for (std::size_t i = 0; i < n; ++i) s += (i % 4 == 0 ? "\n    " : " ") + hex(v[i]) + (i + 1 < n ? "," : "");
    return s;
}
// tanh of appendix D, in C: the same operations in the same order, with its constants
// (portable::inverse_factorial, tanh_series, ln2_hi, ln2_lo, inverse_ln2) written out.
std::string tanh_code() {
    using portable::inverse_factorial;
    using portable::tanh_series;
    return "/* tanh, as ppo.hpp's portable::tanh (appendix D): below 0.55 its Taylor series, above\n"
           "   m / (m + 2) with m = e^(2a) - 1, both computed, one chosen. */\n"
           "static const double ppo_policy_inverse_factorial[12] = {" + list(inverse_factorial.data(), 12) + "};\n"
           "static const double ppo_policy_tanh_series[19] = {" + list(tanh_series.data(), 19) + "};\n"
           "static inline double ppo_policy_two_to(long long k) {  /* 2^k, written into the exponent bits */\n"
           "    unsigned long long bits = (unsigned long long)(k + 1023) << 52;\n"
           "    double d;\n"
           "    memcpy(&d, &bits, sizeof d);\n"
           "    return d;\n"
           "}\n"
           "static inline double ppo_policy_expm1_tail(double r) {  /* Estrin's scheme, as ppo.hpp's estrin<12> */\n"
           "    const double *c = ppo_policy_inverse_factorial;\n"
           "    double level[6], power = r * r;\n"
           "    int k;\n"
           "    for (k = 0; k < 6; ++k) level[k] = c[2 * k] + c[2 * k + 1] * r;\n"
           "    for (k = 0; k < 3; ++k) level[k] = level[2 * k] + level[2 * k + 1] * power;\n"
           "    power *= power;\n"
           "    level[0] = level[0] + level[1] * power;\n"
           "    level[1] = level[2];\n"
           "    power *= power;\n"
           "    level[0] = level[0] + level[1] * power;\n"
           "    return (r * r) * level[0];\n"
           "}\n"
           "static inline double ppo_policy_tanh_sum(double z) {  /* Estrin's scheme, as ppo.hpp's estrin<19> */\n"
           "    const double *c = ppo_policy_tanh_series;\n"
           "    double level[10], power = z * z;\n"
           "    int k;\n"
           "    for (k = 0; k < 9; ++k) level[k] = c[2 * k] + c[2 * k + 1] * z;\n"
           "    level[9] = c[18];\n"
           "    for (k = 0; k < 5; ++k) level[k] = level[2 * k] + level[2 * k + 1] * power;\n"
           "    power *= power;\n"
           "    for (k = 0; k < 2; ++k) level[k] = level[2 * k] + level[2 * k + 1] * power;\n"
           "    level[2] = level[4];\n"
           "    power *= power;\n"
           "    level[0] = level[0] + level[1] * power;\n"
           "    level[1] = level[2];\n"
           "    power *= power;\n"
           "    level[0] = level[0] + level[1] * power;\n"
           "    return level[0];\n"
           "}\n"
           "static inline double ppo_policy_tanh(double x) {\n"
           "    const double ln2_hi = " + hex(portable::ln2_hi) + ", ln2_lo = " + hex(portable::ln2_lo) + ";\n"
           "    double a = (x < 0 ? -x : x) + 0.0, z, small, t, k, r, two_k, m, large, y;  /* + 0.0: |-0| is +0 */\n"
           "    a = a > 20.0 ? 20.0 : a;\n"
           "    z = a * a;\n"
           "    small = a + a * z * ppo_policy_tanh_sum(z);\n"
           "    t = 2.0 * a;\n"
           "    k = (t * " + hex(portable::inverse_ln2) + " + 0x1.8p52) - 0x1.8p52;  /* round_to_integer(t / ln 2) */\n"
           "    r = (t - k * ln2_hi) - k * ln2_lo;\n"
           "    two_k = ppo_policy_two_to((long long)k);\n"
           "    m = ((two_k - 1.0) + two_k * r) + two_k * ppo_policy_expm1_tail(r);\n"
           "    large = m / (m + 2.0);\n"
           "    y = a < 0.55 ? small : large;\n"
           "    return x < 0 || (x == 0 && 1.0 / x < 0) ? -y : y;\n"
           "}\n\n";
}
}  // namespace policy_text

std::string policy_header(const PolicyExport& p) {
    using policy_text::hex;
    using policy_text::list;
    const int layers = int(p.widths.size()) - 1;
    const bool tanh = p.activation == Activation::Tanh;
    std::string h = "/* " + p.made_by + "\n"
                    "   A trained PPO policy, written by --export (ppo.hpp, tools/ppo_tools.hpp section 2.3): it compiles\n"
                    "   as C99 and as C++ with no other file, without fused multiply-adds (ISO modes, or -ffp-contract=off).\n"
                    "     ppo_policy_act(observation, action): PPO_POLICY_OBS_DIM numbers in, as the environment gives them;\n"
                    "     out the action the evaluation takes, " +
                    std::string(p.discrete ? "the index of the most likely one in action[0]"
                                           : "the Gaussian's mean, " + std::string(p.scale_actions ? "stretched from [-1, 1] to the bounds"
                                                                                                   : "clipped to the bounds")) +
                    ". */\n#ifndef PPO_POLICY_H\n#define PPO_POLICY_H\n\n";
    if (tanh) h += "#include <string.h> /* memcpy */\n\n";
    h += "#define PPO_POLICY_OBS_DIM " + std::to_string(p.obs_dim) + "\n#define PPO_POLICY_DISCRETE " + (p.discrete ? "1" : "0") +
         "\n#define PPO_POLICY_ACTION_SIZE " + std::to_string(p.action_size) + "\n\n";
    if (p.normalize)
        h += "/* The observation statistics, frozen: x = (observation - mean) / std, clipped to +-" + hex(p.obs_clip) + ". */\n"
             "static const double ppo_policy_obs_mean[" + std::to_string(p.obs_dim) + "] = {" + list(p.obs_mean.data(), p.obs_mean.size()) +
             "};\nstatic const double ppo_policy_obs_std[" + std::to_string(p.obs_dim) + "] = {" + list(p.obs_std.data(), p.obs_std.size()) + "};\n\n";
    h += "/* The actor's layers, each W[in][out] (row i: input i's weights to every output) then b[out]. */\n";
    std::size_t at = 0;
    for (int l = 0; l < layers; ++l) {
        const std::size_t n = std::size_t(p.widths[l]) * std::size_t(p.widths[l + 1]) + std::size_t(p.widths[l + 1]);
        h += "static const double ppo_policy_layer" + std::to_string(l) + "[" + std::to_string(n) + "] = {" + list(p.params.data() + at, n) + "};\n";
        at += n;
    }
    h += "\n/* One layer, z = b + x W, its sums added in the order of ppo.hpp's layer_forward (the same bits):\n"
         "   with 8 outputs or more, each output's sum split into its even and its odd inputs; with fewer,\n"
         "   into P = 8 / out partial sums over interleaved inputs, added pairwise. */\n"
         "static inline void ppo_policy_layer(int in, int out, const double *w, const double *x, double *z) {\n"
         "    const double *b = w + in * out;\n"
         "    double sum[8][8];\n"
         "    int i, o, p, P, whole, half;\n"
         "    if (out >= 8) {\n"
         "        for (o = 0; o < out; ++o) {\n"
         "            double even = 0.0, odd = 0.0;\n"
         "            for (i = 0; i + 1 < in; i += 2) {\n"
         "                even += w[i * out + o] * x[i];\n"
         "                odd += w[(i + 1) * out + o] * x[i + 1];\n"
         "            }\n"
         "            if (i < in) even += w[i * out + o] * x[i];\n"
         "            z[o] = b[o] + (even + odd);\n"
         "        }\n"
         "        return;\n"
         "    }\n"
         "    P = 8 / out;\n"
         "    whole = in - in % P;\n"
         "    for (p = 0; p < P; ++p)\n"
         "        for (o = 0; o < out; ++o) sum[p][o] = 0.0;\n"
         "    for (i = 0; i < whole; i += P)\n"
         "        for (p = 0; p < P; ++p)\n"
         "            for (o = 0; o < out; ++o) sum[p][o] += w[(i + p) * out + o] * x[i + p];\n"
         "    for (i = whole; i < in; ++i)\n"
         "        for (o = 0; o < out; ++o) sum[0][o] += w[i * out + o] * x[i];\n"
         "    for (half = P / 2; half >= 1; half /= 2)\n"
         "        for (p = 0; p < half; ++p)\n"
         "            for (o = 0; o < out; ++o) sum[p][o] = sum[2 * p][o] + sum[2 * p + 1][o];\n"
         "    for (o = 0; o < out; ++o) z[o] = b[o] + sum[0][o];\n"
         "}\n\n";
    if (tanh) h += policy_text::tanh_code();
    int widest = 0;
    for (int w : p.widths) widest = std::max(widest, w);
    const std::string n_in = std::to_string(p.obs_dim), wide = std::to_string(widest);
    h += "static inline void ppo_policy_act(const double *observation, double *action) {\n"
         "    double a[" + wide + "], b[" + wide + "];\n"
         "    int i;\n";
    if (p.normalize)
        h += "    for (i = 0; i < " + n_in + "; ++i) {\n"
             "        const double z = (observation[i] - ppo_policy_obs_mean[i]) / ppo_policy_obs_std[i];\n"
             "        a[i] = z < -" + hex(p.obs_clip) + " ? -" + hex(p.obs_clip) + " : " + hex(p.obs_clip) + " < z ? " + hex(p.obs_clip) + " : z;\n"
             "    }\n";
    else
        h += "    for (i = 0; i < " + n_in + "; ++i) a[i] = observation[i];\n";
    for (int l = 0; l < layers; ++l) {
        const char* from = l % 2 ? "b" : "a";
        const char* to = l % 2 ? "a" : "b";
        h += "    ppo_policy_layer(" + std::to_string(p.widths[l]) + ", " + std::to_string(p.widths[l + 1]) + ", ppo_policy_layer" +
             std::to_string(l) + ", " + from + ", " + to + ");\n";
        if (l + 1 < layers && p.activation == Activation::Relu)
            h += "    for (i = 0; i < " + std::to_string(p.widths[l + 1]) + "; ++i) " + to + "[i] = " + to + "[i] > 0.0 ? " + to + "[i] : 0.0;\n";
        else if (l + 1 < layers && tanh)
            h += "    for (i = 0; i < " + std::to_string(p.widths[l + 1]) + "; ++i) " + to + "[i] = ppo_policy_tanh(" + to + "[i]);\n";
    }
    const char* out = layers % 2 ? "b" : "a";
    if (p.discrete)
        h += "    {\n        int best = 0;  /* the first of the largest, as std::max_element */\n"
             "        for (i = 1; i < " + std::to_string(p.action_size) + "; ++i)\n"
             "            if (" + out + "[best] < " + out + "[i]) best = i;\n"
             "        action[0] = (double)best;\n    }\n";
    else if (p.scale_actions)
        h += "    for (i = 0; i < " + std::to_string(p.action_size) + "; ++i) {\n"
             "        const double unit = " + out + "[i] < -1.0 ? -1.0 : 1.0 < " + out + "[i] ? 1.0 : " + out + "[i];\n"
             "        action[i] = " + hex(p.action_low) + " + (unit + 1.0) * 0.5 * " + hex(p.action_high - p.action_low) + ";\n    }\n";
    else
        h += "    for (i = 0; i < " + std::to_string(p.action_size) + "; ++i)\n"
             "        action[i] = " + out + "[i] < " + hex(p.action_low) + " ? " + hex(p.action_low) + " : " + hex(p.action_high) + " < " + out +
             "[i] ? " + hex(p.action_high) + " : " + out + "[i];\n";
    h += "}\n\n#endif /* PPO_POLICY_H */\n";
    return h;
}
#endif

// =================================================================================================
// 3. The command line
// =================================================================================================
// The seed's main(): train, save, plot, load, evaluate. Ours does the same, chosen by flags,
// and ends with one line of key=value tokens that scripts (and `make bench`) can read.

// ---- the hyperparameters by name: --set, --config and the page's form ------------------------------
// Every field of ppo::Hyperparameters, by its constant's name in ppo::Defaults and in that order,
// with a line on what it does: what --set changes, --config prints and the page's form shows.
// The sizes (the rollout's, the networks') are not here: they are compile-time, the shape of the
// trainer, and --set refuses them (size_names).
struct HyperparameterField {
    const char* name;
    const char* meaning;
    double Hyperparameters::*real = nullptr;  // the field: exactly one of these four
    int Hyperparameters::*whole = nullptr;
    long long Hyperparameters::*big = nullptr;
    bool Hyperparameters::*flag = nullptr;
    bool gaussian_only = false;  // initial_log_std, scale_actions: a Gaussian policy's

    std::string text(const Hyperparameters& h) const;        // the value, as --set takes it
    bool same(const Hyperparameters& a, const Hyperparameters& b) const;
    std::string set(Hyperparameters& h, const std::string& text) const;  // "" if taken, else why not
    const char* kind() const;                                // "a number", "a whole number", "true or false"
};
const std::vector<HyperparameterField>& hyperparameter_fields();
extern const char* const size_names[5];  // num_envs, num_steps, activation, actor, critic

// The field named `name`, or null.
const HyperparameterField* hyperparameter_field(const std::string& name);

// Options::settings applied to `h`, a configuration's values, for a policy that is Gaussian or
// not, with a batch of `batch_size`: "" if every one is taken, else why not (exit 2).
std::string apply_settings(const std::vector<std::string>& settings, Hyperparameters& h, bool gaussian, int batch_size);

struct Options : RunOptions {  // ppo.hpp's (seed, steps, evaluation, render, quiet, early stop, save, load), and:
    std::string csv_path, plot_path, stats_path, dashboard_path, replay_path, live_replay_path, preset;
    std::string graph_path;         // --graph: one sample's graph
    std::string export_path;        // --export: the trained actor as a C header
    long long graph_minibatch = 1;  // the minibatch it comes from, counted over training
    int graph_sample = 1;           // the sample within it; 0: the first whose ratio was clipped
    // --help: run() prints the usage, with the configuration's budget, and returns 0.
    bool help = false;
    bool show_config = false;          // --config: run() prints the configuration, and returns 0
    std::vector<std::string> settings; // --set NAME=VALUE, each as given, in order
    std::string program;               // argv[0], for the usage
    std::vector<std::string> presets;  // the program's presets, for the usage
};

// `budget` and `rollout` (the configuration's total_steps and steps per rollout): 0 if not known.
inline void print_usage(std::FILE* out, const char* program, const std::vector<std::string>& presets,
                        long long budget = 0, long long rollout = 0) {
    std::fprintf(out, "usage: %s [flags]\n  --seed N            random seed (default 1)\n", program);
    if (budget > 0)
        std::fprintf(out, "  --steps N           budget of environment steps (default %lld, rounded up\n"
                          "                      to whole rollouts of %lld steps)\n", budget, rollout);
    else
        std::fprintf(out, "  --steps N           budget of environment steps (default: the program's; --help says)\n");
    std::fprintf(out,
                 "  --eval-episodes N   episodes of the final evaluation (default 100)\n"
                 "  --render            draw the first evaluation episode in the terminal\n"
                 "  --save PATH         save the trained agent\n"
                 "  --load PATH         evaluate a saved agent instead of training\n"
                 "  --csv PATH          write the training curve as CSV\n"
                 "  --plot PATH         draw the training curve as SVG\n"
                 "  --stats PATH        write CleanRL's statistics of every update as CSV\n"
                 "  --dashboard PATH    draw those statistics and the return curve as one SVG\n"
                 "  --replay PATH       write the first evaluation episode as an animated SVG\n"
                 "  --live-replay PATH  while training, rewrite PATH with one episode of the current\n"
                 "                      policy as an animated SVG, after update 1 and every few updates\n"
                 "  --export PATH       write the trained (or loaded) actor as a C header: its weights and\n"
                 "                      ppo_policy_act(observation, action), C99 and C++, no other file\n"
                 "  --graph PATH        draw one sample's loss as an SVG of its graph: the op, value and gradient\n"
                 "                      of every node (sample 1 of minibatch 1; with --load, of a fresh rollout)\n"
                 "  --graph-minibatch M the M-th minibatch of training instead (counted over epochs and updates)\n"
                 "  --graph-sample K    the K-th sample of that minibatch instead, or 'clipped': the first\n"
                 "                      sample from there on whose policy loss took the clipped term\n"
                 "  --no-early-stop     train for the whole budget (no periodic evaluations either)\n"
                 "  --quiet             print only the final result line\n"
                 "  --set NAME=VALUE    this run with hyperparameter NAME at VALUE instead of the program's\n"
                 "                      constant (repeatable; --config lists the names; sizes need a rebuild)\n"
                 "  --config            print the configuration a run uses: every hyperparameter, its value,\n"
                 "                      and whether it is the default; then exit\n");
    if (!presets.empty()) {
        std::fprintf(out, "  --preset NAME       a named configuration:");
        for (const std::string& p : presets) std::fprintf(out, " %s", p.c_str());
        std::fprintf(out, "\n");
    }
    std::fprintf(out, "  --help              show this help\n");
}

// What the command line asked for, or why it cannot be done. read_command_line only reads and
// checks (it never exits, so a fuzzer can call it); parse_options acts on the answer.
struct CommandLine {
    Options options;
    bool help = false;  // --help: print the usage and exit 0
    std::string error;  // not empty: what was wrong (exit 2)
};

// Reads and checks the flags; never exits (a fuzzer calls it).
CommandLine read_command_line(int argc, char** argv, const std::vector<std::string>& presets = {});

struct RefusedFlag {
    std::string why;
};

#ifdef PPO_TOOLS_IMPLEMENTATION
// A number as the shortest text that reads back as the same double.
std::string shortest_text(double v) {
    char buf[32];
    if (v == std::floor(v) && std::abs(v) < 1e15) {  // a whole number: 10, not 1e+01
        std::snprintf(buf, sizeof buf, "%.0f", v);
        return buf;
    }
    for (int digits = 1; digits <= 17; ++digits) {
        std::snprintf(buf, sizeof buf, "%.*g", digits, v);
        if (std::strtod(buf, nullptr) == v) break;
    }
    return buf;
}

const std::vector<HyperparameterField>& hyperparameter_fields() {
    using H = Hyperparameters;
    auto real = [](const char* n, double H::*f, const char* m, bool g = false) { HyperparameterField x{n, m}; x.real = f; x.gaussian_only = g; return x; };
    auto whole = [](const char* n, int H::*f, const char* m) { HyperparameterField x{n, m}; x.whole = f; return x; };
    auto flag = [](const char* n, bool H::*f, const char* m, bool g = false) { HyperparameterField x{n, m}; x.flag = f; x.gaussian_only = g; return x; };
    HyperparameterField budget{"total_steps", "budget of environment steps, rounded up to whole rollouts"};
    budget.big = &H::total_steps;
    static const std::vector<HyperparameterField> fields{
        budget,
        real("gamma", &H::gamma, "discount: how far ahead rewards count"),
        real("gae_lambda", &H::gae_lambda, "GAE's bias/variance knob (1: the seed's returns)"),
        flag("bootstrap_truncated", &H::bootstrap_truncated, "a time limit bootstraps from V where it cut (false: that step's advantage is 0)"),
        whole("update_epochs", &H::update_epochs, "passes over each rollout"),
        whole("num_minibatches", &H::num_minibatches, "minibatches per pass (they must divide the batch)"),
        real("clip_range", &H::clip_range, "epsilon: how far the ratio may move from 1"),
        real("entropy_coef", &H::entropy_coef, "weight of the entropy bonus (exploration)"),
        real("value_coef", &H::value_coef, "weight of the critic's loss"),
        flag("clip_value_loss", &H::clip_value_loss, "the critic's loss clipped around the old values"),
        flag("normalize_advantages", &H::normalize_advantages, "advantages per minibatch to mean 0, std 1"),
        flag("advantage_std_unbiased", &H::advantage_std_unbiased, "that std over n - 1, as torch.std (false: over n, RLtools)"),
        real("max_grad_norm", &H::max_grad_norm, "global gradient-norm clip (0: off)"),
        real("target_kl", &H::target_kl, "stop an update's epochs past this KL (0: off)"),
        real("learning_rate_actor", &H::learning_rate_actor, "Adam's step for the actor (and its log std)"),
        real("learning_rate_critic", &H::learning_rate_critic, "Adam's step for the critic"),
        flag("anneal_lr", &H::anneal_lr, "both rates fall linearly over the budget"),
        real("adam_eps", &H::adam_eps, "Adam's epsilon (PyTorch's default: 1e-8)"),
        real("adam_eps_sqrt", &H::adam_eps_sqrt, "a floor under Adam's sqrt (RLtools: 1e-8; 0: none, PyTorch)"),
        flag("orthogonal_init", &H::orthogonal_init, "CleanRL's orthogonal init, gain sqrt(2) (false: PyTorch's uniform)"),
        real("actor_last_layer_scale", &H::actor_last_layer_scale, "the actor's output layer gain (small: a near-uniform first policy)"),
        real("critic_last_layer_scale", &H::critic_last_layer_scale, "the critic's output layer gain"),
        flag("normalize_observations", &H::normalize_observations, "running mean/std of observations (frozen at evaluation)"),
        whole("obs_stats_warmup_rollouts", &H::obs_stats_warmup_rollouts, "above 0: the statistics freeze after that many rollouts (RLtools)"),
        real("obs_clip", &H::obs_clip, "bound of a normalized observation"),
        flag("normalize_rewards", &H::normalize_rewards, "rewards divided by the std of the discounted return"),
        real("reward_clip", &H::reward_clip, "bound of a scaled reward"),
        flag("early_stop", &H::early_stop, "stop once a periodic evaluation passes the threshold"),
        whole("eval_every_updates", &H::eval_every_updates, "how often that deterministic evaluation runs, in updates"),
        whole("periodic_eval_episodes", &H::periodic_eval_episodes, "the episodes of each periodic evaluation"),
        whole("log_every_episodes", &H::log_every_episodes, "a progress line every that many episodes"),
        real("initial_log_std", &H::initial_log_std, "the Gaussian's log std at the start (learned)", true),
        flag("scale_actions", &H::scale_actions, "actions in [-1, 1] stretched to the bounds (false: clipped to them)", true),
    };
    return fields;
}
const char* const size_names[5] = {"num_envs", "num_steps", "activation", "actor", "critic"};

const HyperparameterField* hyperparameter_field(const std::string& name) {
    for (const HyperparameterField& f : hyperparameter_fields())
        if (name == f.name) return &f;
    return nullptr;
}

std::string HyperparameterField::text(const Hyperparameters& h) const {
    if (real) return shortest_text(h.*real);
    if (whole) return std::to_string(h.*whole);
    if (big) return std::to_string(h.*big);
    return h.*flag ? "true" : "false";
}
bool HyperparameterField::same(const Hyperparameters& a, const Hyperparameters& b) const {
    if (real) return a.*real == b.*real;
    if (whole) return a.*whole == b.*whole;
    if (big) return a.*big == b.*big;
    return a.*flag == b.*flag;
}
const char* HyperparameterField::kind() const {
    return real ? "a number" : flag ? "true or false" : "a whole number";
}
// One rule for every kind: the whole text is the value, with nothing around it (no spaces, no
// '+'), as C++ would read the constant: strtod's and strtoll's own rounding and range.
std::string HyperparameterField::set(Hyperparameters& h, const std::string& value) const {
    const std::string refused = std::string(name) + " is " + kind() + ", not '" + value + "'";
    if (flag) {
        if (value != "true" && value != "false") return refused;
        h.*flag = value == "true";
        return "";
    }
    if (value.empty() || !(value[0] == '-' || value[0] == '.' || (value[0] >= '0' && value[0] <= '9'))) return refused;
    char* end = nullptr;
    errno = 0;
    if (real) {
        const double v = std::strtod(value.c_str(), &end);
        if (*end != '\0' || errno == ERANGE || !std::isfinite(v)) return refused;
        h.*real = v;
        return "";
    }
    const long long v = std::strtoll(value.c_str(), &end, 10);
    if (*end != '\0' || errno == ERANGE) return refused;
    if (whole && (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())) return std::string(name) + " must fit an int, not " + value;
    if (whole) h.*whole = int(v);
    else h.*big = v;
    return "";
}

std::string apply_settings(const std::vector<std::string>& settings, Hyperparameters& h, bool gaussian, int batch_size) {
    if (settings.empty()) return "";
    std::string all;
    for (const std::string& given : settings) {
        const std::size_t equals = given.find('=');
        const HyperparameterField* field = hyperparameter_field(given.substr(0, equals));
        if (!field) return "--set: unknown hyperparameter '" + given.substr(0, equals) + "'";
        if (field->gaussian_only && !gaussian)
            return "--set " + given + ": a categorical policy has no initial_log_std or scale_actions (a Gaussian policy's: ppo::ContinuousDefaults)";
        const std::string refused = field->set(h, given.substr(equals + 1));
        if (!refused.empty()) return "--set " + given + ": " + refused;
        all += " " + given;
    }
    if (const char* why = hyperparameter_problem(h, batch_size)) return "--set" + all + ": " + why;
    return "";
}

// For a name that is not one: " (did you mean NEAREST?)", the known name fewest edits away, if it
// is near enough to be a slip.
std::string nearest_name(const std::string& name) {
    auto distance = [](const std::string& a, const std::string& b) {
        std::vector<std::size_t> row(b.size() + 1);
        for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
        for (std::size_t i = 1; i <= a.size(); ++i) {
            std::size_t diagonal = row[0];
            row[0] = i;
            for (std::size_t j = 1; j <= b.size(); ++j) {
                const std::size_t up = row[j];
                row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
                diagonal = up;
            }
        }
        return row[b.size()];
    };
    // The start of a name counts as near (CleanRL's learning_rate: learning_rate_actor).
    std::vector<std::string> names;
    for (const HyperparameterField& f : hyperparameter_fields()) names.push_back(f.name);
    names.insert(names.end(), std::begin(size_names), std::end(size_names));
    std::string best;
    std::size_t best_distance = std::string::npos;
    for (const std::string& known : names) {
        const std::size_t d = known.rfind(name, 0) == 0 && name.size() >= 4 ? 1 : distance(name, known);
        if (d < best_distance) best_distance = d, best = known;
    }
    return best_distance <= std::max<std::size_t>(2, name.size() / 3) ? " (did you mean " + best + "?)" : " (--config lists them)";
}

// Reads every flag into `o`; returns true for --help; throws RefusedFlag on the first bad one.
inline bool read_flags(int argc, char** argv, const std::vector<std::string>& presets, Options& o) {
    auto bad = [](const std::string& why) { throw RefusedFlag{why}; };
    auto value = [&](int& i) -> std::string {
        if (i + 1 >= argc) bad(std::string(argv[i]) + " needs a value");
        return argv[++i];
    };
    auto file_name = [&](int& i) -> std::string {  // an empty name would silently mean "not given"
        const std::string flag = argv[i], name = value(i);
        if (name.empty()) bad(flag + " needs a file name, not an empty one");
        return name;
    };
    auto number = [&](int& i, long long low, long long high) -> long long {
        const std::string flag = argv[i], text = value(i);
        char* end = nullptr;
        errno = 0;
        const long long n = std::strtoll(text.c_str(), &end, 10);
        // One rule: the digits and nothing else (strtoll alone would take " 3" and "+3", not "3 ").
        if (text.empty() || !(text[0] >= '0' && text[0] <= '9') || *end != '\0' || errno == ERANGE || n < low || n > high)
            bad(flag + " needs a whole number from " + std::to_string(low) + " to " + std::to_string(high) + ", not '" + text + "'");
        return n;
    };
    // --set NAME=VALUE: a known name, not a size, not given before, and a value of its kind.
    auto setting = [&](int& i) -> std::string {
        const std::string given = value(i), name = given.substr(0, given.find('='));
        if (given.find('=') == std::string::npos) bad("--set needs NAME=VALUE, not '" + given + "'");
        for (const char* size : size_names)
            if (name == size)
                bad("--set " + name + ": " + name + " is a size, fixed when the program is compiled (the trainer's arrays "
                    "are that big): change it in the program's source and make, or build a changed copy with "
                    "tutorial/experiment.sh PROGRAM.cpp " + name + "=VALUE");
        const HyperparameterField* field = hyperparameter_field(name);
        if (!field) bad("--set: unknown hyperparameter '" + name + "'" + nearest_name(name));
        for (const std::string& before : o.settings)
            if (before.substr(0, before.find('=')) == name) bad("--set " + name + " is given twice");
        Hyperparameters scratch{};
        const std::string refused = field->set(scratch, given.substr(given.find('=') + 1));
        if (!refused.empty()) bad("--set " + given + ": " + refused);
        return given;
    };
    std::vector<std::string> seen;  // a flag given twice is refused: which one was meant?
    for (int i = 1; i < argc; ++i) {
        const std::string flag = argv[i];
        if (flag != "--set" && std::find(seen.begin(), seen.end(), flag) != seen.end()) bad(flag + " is given twice");
        seen.push_back(flag);
        if (flag == "--help" || flag == "-h") return true;
        else if (flag == "--seed") o.seed = std::uint64_t(number(i, 0, 1LL << 62));
        else if (flag == "--steps") o.steps = number(i, 1, 1LL << 40);
        else if (flag == "--eval-episodes") o.eval_episodes = int(number(i, 1, 1000000));
        else if (flag == "--render") o.render = true;
        else if (flag == "--save") o.save_path = file_name(i);
        else if (flag == "--load") o.load_path = file_name(i);
        else if (flag == "--csv") o.csv_path = file_name(i);
        else if (flag == "--plot") o.plot_path = file_name(i);
        else if (flag == "--stats") o.stats_path = file_name(i);
        else if (flag == "--dashboard") o.dashboard_path = file_name(i);
        else if (flag == "--replay") o.replay_path = file_name(i);  // with --load too: watch a saved agent
        else if (flag == "--live-replay") o.live_replay_path = file_name(i);
        else if (flag == "--graph") o.graph_path = file_name(i);
        else if (flag == "--export") o.export_path = file_name(i);  // with --load too: export a saved agent
        else if (flag == "--graph-minibatch") o.graph_minibatch = number(i, 1, 1LL << 40);
        else if (flag == "--graph-sample") {
            if (i + 1 < argc && std::string(argv[i + 1]) == "clipped") o.graph_sample = 0, ++i;
            else o.graph_sample = int(number(i, 1, 1000000));
        }
        else if (flag == "--no-early-stop") o.early_stop = false;
        else if (flag == "--quiet") o.quiet = true;
        else if (flag == "--config") o.show_config = true;
        else if (flag == "--set") o.settings.push_back(setting(i));
        else if (flag == "--preset" && !presets.empty()) {
            o.preset = value(i);
            if (std::find(presets.begin(), presets.end(), o.preset) == presets.end()) bad("unknown preset '" + o.preset + "'");
        } else if (flag == "--preset") bad("--preset: this program has no presets");
        else bad("unknown flag '" + flag + "'");
    }
    if (o.render && o.quiet) bad("--render draws the episode, --quiet prints only the result line: choose one");
    for (const std::string& given : o.settings) {
        if (o.steps > 0 && given.rfind("total_steps=", 0) == 0) bad("--steps and --set total_steps both give the budget: choose one");
        if (!o.early_stop && given.rfind("early_stop=", 0) == 0) bad("--no-early-stop and --set early_stop both say whether to stop early: choose one");
    }
    const bool graph_sample_given = std::find(seen.begin(), seen.end(), "--graph-sample") != seen.end();
    const bool graph_minibatch_given = std::find(seen.begin(), seen.end(), "--graph-minibatch") != seen.end();
    if (o.graph_path.empty() && (graph_sample_given || graph_minibatch_given))
        bad(std::string(graph_sample_given ? "--graph-sample" : "--graph-minibatch") + " chooses what --graph draws: give --graph PATH too");
    // --load evaluates a saved agent and trains nothing: the flags that shape training would do
    // nothing, so they are refused rather than silently ignored.
    if (!o.load_path.empty()) {
        if (o.steps > 0) bad("--steps does nothing with --load (which trains nothing)");
        if (!o.early_stop) bad("--no-early-stop does nothing with --load (which trains nothing)");
        if (!o.csv_path.empty()) bad("--csv does nothing with --load (there is no training curve)");
        if (!o.plot_path.empty()) bad("--plot does nothing with --load (there is no training curve)");
        if (!o.stats_path.empty()) bad("--stats does nothing with --load (there are no updates)");
        if (!o.dashboard_path.empty()) bad("--dashboard does nothing with --load (there are no updates)");
        if (!o.live_replay_path.empty()) bad("--live-replay does nothing with --load (there is no training to watch)");
        if (!o.settings.empty()) bad("--set does nothing with --load (the checkpoint holds what it was trained with)");
        if (graph_minibatch_given && o.graph_minibatch > 1)
            bad("--graph-minibatch: with --load nothing is trained, so --graph draws from the fresh rollout's first minibatch");
        if (o.graph_sample == 0)
            bad("--graph-sample clipped: with --load nothing is trained, so every ratio of the fresh rollout is 1 and none is clipped");
    }
    // Two names for one file would overwrite each other (or the checkpoint being read): the same
    // name, or any two names that will be one file (one_file).
    const std::vector<std::pair<const char*, const std::string*>> files{
        {"--load", &o.load_path}, {"--save", &o.save_path}, {"--csv", &o.csv_path}, {"--plot", &o.plot_path},
        {"--stats", &o.stats_path}, {"--dashboard", &o.dashboard_path}, {"--replay", &o.replay_path},
        {"--live-replay", &o.live_replay_path}, {"--graph", &o.graph_path}, {"--export", &o.export_path}};
    for (std::size_t i = 0; i < files.size(); ++i)
        for (std::size_t j = i + 1; j < files.size(); ++j) {
            const std::string &a = *files[i].second, &b = *files[j].second;
            if (a.empty() || b.empty()) continue;
            if (one_file(a, b))
                bad(std::string(files[i].first) + " and " + files[j].first + " name the same file" +
                    (a == b ? "" : " (" + a + ", " + b + ")"));
        }
    // Every output must be writable before training starts, not only after it.
    for (std::size_t i = 1; i < files.size(); ++i)
        if (!files[i].second->empty()) {
            const std::string unusable = check_output(*files[i].second);
            if (!unusable.empty()) bad(std::string(files[i].first) + ": " + unusable);
        }
    return false;
}

CommandLine read_command_line(int argc, char** argv, const std::vector<std::string>& presets) {
    CommandLine result;
    try {
        result.help = read_flags(argc, argv, presets, result.options);
    } catch (const RefusedFlag& refused) {
        result.error = refused.why;
    }
    return result;
}
#endif

// Parses argv; on a bad flag prints what was wrong and the usage, and exits with code 2.
Options parse_options(int argc, char** argv, const std::vector<std::string>& presets = {});
#ifdef PPO_TOOLS_IMPLEMENTATION
Options parse_options(int argc, char** argv, const std::vector<std::string>& presets) {
#ifdef PPO_HAVE_POSIX
    // Past a file size limit (ulimit -f) a write would kill the program (SIGXFSZ) and leave its
    // temporary behind; ignored, the write fails (EFBIG) and write_file cleans up and says so.
    signal(SIGXFSZ, SIG_IGN);
#endif
    const CommandLine command_line = read_command_line(argc, argv, presets);
    if (command_line.help) {  // printed by run(), which knows the configuration's budget
        Options options = command_line.options;
        options.help = true;
        options.program = argv[0];
        options.presets = presets;
        return options;
    }
    if (!command_line.error.empty()) {
        std::fprintf(stderr, "%s: %s\n", argv[0], command_line.error.c_str());
        print_usage(stderr, argv[0], presets);
        std::exit(2);
    }
    Options options = command_line.options;
    options.program = argv[0];  // for --config
    return options;
}
#endif

// The title of every figure a run writes: "PPO on CartPole-v1, seed 1".
std::string run_title(const char* env_name, std::uint64_t seed);
#ifdef PPO_TOOLS_IMPLEMENTATION
std::string run_title(const char* env_name, std::uint64_t seed) {
    return std::string("PPO on ") + env_name + ", seed " + std::to_string(seed);
}
#endif


// --csv, --stats, --dashboard and --plot: whichever were asked for. Returns whether all were written.
bool write_training_outputs(const Options& options, const TrainResult& result, double solved_return, bool gaussian,
                            double max_grad_norm, const std::string& title);
std::string write_replay(const std::string& path, const ReplayFrames& episode, const std::string& title);
bool write_live_replay(const Options& options, const ReplayFrames& episode, const std::string& title);
#ifdef PPO_TOOLS_IMPLEMENTATION
bool write_training_outputs(const Options& options, const TrainResult& result, double solved_return, bool gaussian,
                            double max_grad_norm, const std::string& title) {
    bool ok = true;
    if (!options.csv_path.empty()) ok = report_error(write_file(options.csv_path, csv_text(result.curve))) && ok;
    if (!options.stats_path.empty()) ok = report_error(write_file(options.stats_path, stats_csv_text(result.update_log))) && ok;
    if (!options.dashboard_path.empty())
        ok = report_error(write_file(options.dashboard_path, svg_dashboard(result, solved_return, gaussian, max_grad_norm, title))) && ok;
    if (!options.plot_path.empty()) ok = report_error(write_file(options.plot_path, svg_plot(result, solved_return, title))) && ok;
    return ok;
}
std::string write_replay(const std::string& path, const ReplayFrames& episode, const std::string& title) {
    return write_file(path, svg_replay(episode, title));
}
bool write_live_replay(const Options& options, const ReplayFrames& episode, const std::string& title) {
    const std::string error = write_replay(options.live_replay_path, episode, title);
    if (!error.empty()) std::fprintf(stderr, "error: --live-replay: %s\n", error.c_str());
    return error.empty();
}
#endif

// --live-replay: after update 1 and every eval_every_updates updates, one greedy episode of the
// policy as it is now, always from the same start (the final evaluation's first), written over
// PATH. It uses evaluate(), which neither learns nor touches training's environments or random
// numbers, so the run's numbers are those of a run without it. A file that cannot be written is
// reported and training goes on; the run then ends with exit status 1. Returns -1 if it was not
// its turn, else whether the file was written.
template <class S>
int write_live_replay(Agent<S>& agent, const Options& options, long long update) {
    using Env = typename S::Env;
    if (update != 1 && update % agent.hyper.eval_every_updates != 0) return -1;
    PlayedEpisode<Env> episode;
    evaluate(agent, 1, final_evaluation_seed(options.seed), false, &episode);
    return write_live_replay(options, replay_frames(episode), run_title(Env::name, options.seed) + ", after update " + std::to_string(update));
}

// --graph: which sample to draw (Options), on whose tape, and the picture once drawn; it is
// written with the other outputs, after training.
template <class A>
struct GraphRequest {
    const Options* options;
    A* agent;
    GraphFacts facts;
    std::string from;  // where the rollout came from, if not from training
    std::string svg;
    long long minibatches_seen = 0;
};

template <class A>
GraphRequest<A> graph_request(const Options& options, A& agent) {
    using Model = typename A::Model;
    GraphRequest<A> g{&options, &agent, GraphFacts{}, "", "", 0};
    g.facts.own_offset = Model::own_offset;
    g.facts.num_own_params = A::Policy::num_own_params;
    g.facts.critic_offset = Model::critic_offset;
    g.facts.obs_dim = A::obs_dim;
    g.facts.action_size = Model::action_size;
    g.facts.discrete = A::Policy::discrete;
    g.facts.minibatch_size = A::batch_size / agent.hyper.num_minibatches;
    g.facts.clip_range = agent.hyper.clip_range;
    g.facts.title = run_title(A::Env::name, options.seed);
    return g;
}

// --graph, as TrainOptions::watch: at the chosen minibatch, draws the chosen sample (or, for
// 'clipped', the first clipped one from there on).
template <class A>
void draw_requested_graph(const TrainingMoment& now, void* context) {
    if (!now.minibatch) return;  // after an update: nothing to draw
    const MinibatchPlace& place = *now.minibatch;
    GraphRequest<A>& g = *static_cast<GraphRequest<A>*>(context);
    g.minibatches_seen = place.number;
    if (!g.svg.empty() || place.number < g.options->graph_minibatch) return;
    const bool clipped_only = g.options->graph_sample == 0;
    const int first = clipped_only ? 0 : g.options->graph_sample - 1, last = clipped_only ? place.batch.size - 1 : first;
    for (int k = first; k <= last && g.svg.empty(); ++k) {
        g.facts.where = g.from + "update " + std::to_string(place.update) + ", epoch " + std::to_string(place.epoch) + ", minibatch " +
                        std::to_string(place.in_epoch) + " of " + std::to_string(place.per_epoch) + " (minibatch " +
                        std::to_string(place.number) + " of training), sample " + std::to_string(k + 1) + " of " +
                        std::to_string(place.batch.size) + " (rollout row " + std::to_string(place.batch.indices[k]) + ")";
        g.svg = draw_sample_graph(g.agent->model, place.batch, place.settings, k, clipped_only, g.facts);
    }
}

// --graph with --load: the loaded agent plays a fresh rollout (as training's first would) and its
// first minibatch is drawn. A copy plays it, so the agent evaluated after is the one loaded.
// Returns false if its loss was not finite (said on stderr, as in training, which exits 1 too).
template <class S>
bool draw_graph_of_loaded(const Agent<S>& loaded, GraphRequest<Agent<S>>& graph) {
    auto copy = std::make_unique<Agent<S>>(loaded);
    copy->hyper.obs_stats_warmup_rollouts = 0;  // its statistics are the checkpoint's
    graph.agent = copy.get();
    graph.from = "a fresh rollout of " + graph.options->load_path + ": ";
    TrainOptions train_options;
    train_options.seed = graph.options->seed;
    train_options.total_steps = 1;  // one rollout, one update
    train_options.early_stop = false;
    train_options.quiet = true;
    train_options.watch = draw_requested_graph<Agent<S>>;
    train_options.watch_context = &graph;
    auto trainer = std::make_unique<Trainer<S>>(*copy, graph.options->seed);
    return !trainer->train(train_options).diverged;
}

// --graph: writes the picture if it was drawn (`svg` not empty); returns whether it was.
bool write_graph(const Options& o, const std::string& svg, long long minibatches_seen);
#ifdef PPO_TOOLS_IMPLEMENTATION
bool write_graph(const Options& o, const std::string& svg, long long minibatches_seen) {
    if (svg.empty()) {
        std::fprintf(stderr, "error: --graph: %s after %lld minibatches, %s; %s was not written\n",
                     o.load_path.empty() ? "training ended" : "the fresh rollout's update ended", minibatches_seen,
                     o.graph_sample == 0 ? "and no sample from the chosen minibatch on was clipped" : "before the chosen minibatch",
                     o.graph_path.c_str());
        return false;
    }
    return report_error(write_file(o.graph_path, svg));
}
#endif


// ---- --config: the configuration a run uses --------------------------------------------------------
// Every hyperparameter by its name in ppo::Defaults, with its value and whether it is the
// default's: CleanRL's (ppo::Defaults, or ppo::ContinuousDefaults for a Gaussian policy, whichever
// the configuration derives from) or changed by the configuration. Then the sizes, which are
// compile-time: the rollout's and the networks'. (The printing is a plain function, compiled once,
// so that a program's own file, rebuilt after each changed constant, only fills ConfigReport.)

// What --config prints, as plain values.
struct ConfigReport {
    std::string program, preset, env_name, defaults_name;
    Hyperparameters hyper, defaults, programs;  // the run's (after --set), the defaults', the program's
    std::vector<std::string> settings;          // --set
    bool gaussian;
    int num_envs, default_num_envs, num_steps, default_num_steps;
    std::vector<int> actor_widths, critic_widths;
    Activation actor_activation, critic_activation;
    long long steps;  // --steps, or -1
};
void print_config(const ConfigReport& report);

template <class Config>
void print_config(const Options& options, const Hyperparameters& h, const Hyperparameters& programs) {
    using Base = std::conditional_t<std::is_base_of<ContinuousDefaults, Config>::value, ContinuousDefaults, Defaults>;
    using Model = ModelOf<Config>;
    using Actor = typename Model::Actor;
    using Critic = typename Model::Critic;
    print_config(ConfigReport{options.program, options.preset, Config::Env::name,
                              std::is_same<Base, ContinuousDefaults>::value ? "ppo::ContinuousDefaults, CleanRL's ppo_continuous_action.py"
                                                                            : "ppo::Defaults, CleanRL's ppo.py",
                              h, constants_of<Base>(), programs, options.settings, !Model::Policy::discrete, Config::num_envs, Base::num_envs,
                              Config::num_steps, Base::num_steps, std::vector<int>(Actor::widths.begin(), Actor::widths.end()),
                              std::vector<int>(Critic::widths.begin(), Critic::widths.end()), Actor::activation,
                              Critic::activation, options.steps});
}

#ifdef PPO_TOOLS_IMPLEMENTATION
namespace config_report {

void line(const char* name, int value, int default_value, const char* meaning) {
    const std::string status = value == default_value ? "default" : "changed (default " + std::to_string(default_value) + ")";
    std::printf("  %-26s %-12d %-34s  %s\n", name, value, status.c_str(), meaning);
}

std::string network(const std::vector<int>& widths, Activation activation) {
    std::string s;
    for (int w : widths) s += (s.empty() ? "" : " -> ") + std::to_string(w);
    return s + ", " + activation_name(activation) + " hidden layers";
}
}  // namespace config_report

void print_config(const ConfigReport& r) {
    using config_report::line;
    std::printf("the configuration of %s%s%s, on %s (default: the value of %s)\n", r.program.c_str(),
                r.preset.empty() ? "" : " --preset ", r.preset.c_str(), r.env_name.c_str(), r.defaults_name.c_str());
    for (const HyperparameterField& f : hyperparameter_fields()) {
        if (f.gaussian_only && !r.gaussian) continue;
        bool set = false;
        for (const std::string& given : r.settings) set = set || given.substr(0, given.find('=')) == f.name;
        std::string status = f.same(r.hyper, r.defaults) ? "default" : "changed (default " + f.text(r.defaults) + ")";
        if (set) status = "--set (the program's " + f.text(r.programs) + ", default " + f.text(r.defaults) + ")";
        std::printf("  %-26s %-12s %-34s  %s\n", f.name, f.text(r.hyper).c_str(), status.c_str(), f.meaning);
    }
    std::printf("sizes (compile time: a new shape is a rebuild)\n");
    line("num_envs", r.num_envs, r.default_num_envs, "environments played side by side");
    line("num_steps", r.num_steps, r.default_num_steps, "steps per environment per rollout (batch: num_envs x num_steps)");
    std::printf("  %-26s %s\n", "actor", config_report::network(r.actor_widths, r.actor_activation).c_str());
    std::printf("  %-26s %s\n", "critic", config_report::network(r.critic_widths, r.critic_activation).c_str());
    if (r.steps > 0) std::printf("  (this run's budget: --steps %lld, instead of total_steps)\n", r.steps);
}
#endif

// What the flags ask a run to write besides the checkpoint, at the points ppo.hpp's run_shape
// gives them (its NoOutputs has the same members, and does nothing in each).
template <class S>
struct Outputs {
    using A = Agent<S>;
    using Env = typename S::Env;
    using Options = ppo::Options;
    static constexpr WriteFile write_file = ppo::write_file;  // the defended one (section 1)

    const Options& options;
    A& agent;
    GraphRequest<A> graph;
    PlayedEpisode<Env> first;  // the final evaluation's first episode, for --replay
    int live_written = 0, live_failed = 0;
    TrainResult trained;       // what training did (its steps and updates), for --export's first lines

    Outputs(const Options& o, A& a) : options(o), agent(a), graph(graph_request(o, a)) {}

    // Before anything, what the flags ask and this program cannot do.
    int refusal() const {
        if (!contract::has_svg_drawing<Env>::value && (!options.replay_path.empty() || !options.live_replay_path.empty())) {
            std::fprintf(stderr, "error: --%s: %s has no SVG drawing (seconds_per_step, svg_scene, svg_pose)\n",
                         options.replay_path.empty() ? "live-replay" : "replay", Env::name);
            return 2;
        }
        if (!options.graph_path.empty() && options.load_path.empty()) {  // a minibatch the budget never reaches
            const Hyperparameters& h = agent.hyper;
            const long long budget = options.steps > 0 ? options.steps : h.total_steps;
            const long long updates = (budget + A::batch_size - 1) / A::batch_size;
            const long long most = updates * h.update_epochs * h.num_minibatches;
            if (options.graph_minibatch > most) {
                std::fprintf(stderr, "error: --graph-minibatch %lld: training has at most %lld minibatches (%lld updates x %d epochs x %d)\n",
                             options.graph_minibatch, most, updates, h.update_epochs, h.num_minibatches);
                return 2;
            }
        }
        if (!options.graph_path.empty() && options.graph_sample > A::batch_size / agent.hyper.num_minibatches) {
            std::fprintf(stderr, "error: --graph-sample %d: a minibatch has %d samples\n", options.graph_sample,
                         A::batch_size / agent.hyper.num_minibatches);
            return 2;
        }
        return 0;
    }

    // --live-replay after each update, --graph before its minibatch: one watch for both.
    void watch(TrainOptions& train_options) {
        if (options.live_replay_path.empty() && options.graph_path.empty()) return;
        train_options.watch = [](const TrainingMoment& now, void* context) {
            Outputs& self = *static_cast<Outputs*>(context);
            if (!self.options.graph_path.empty()) draw_requested_graph<A>(now, &self.graph);
            if constexpr (contract::has_svg_drawing<Env>::value)
                if (!now.minibatch && !self.options.live_replay_path.empty()) {
                    const int written = write_live_replay(self.agent, self.options, now.update);
                    if (written >= 0) ++(written ? self.live_written : self.live_failed);
                }
        };
        train_options.watch_context = this;
    }

    // After training (or loading) and saving: --graph of a loaded agent is drawn now; then the
    // curve, the statistics, the dashboard, the plot and the graph are written.
    bool after_training(const TrainResult& result) {
        bool ok = true;
        if (!options.load_path.empty() && !options.graph_path.empty()) ok = draw_graph_of_loaded<S>(agent, graph);
        if (live_failed > 0) {  // reported as they happened; a run whose picture was not kept is not a success
            std::fprintf(stderr, "error: --live-replay: %d of %d rewrites of %s failed\n", live_failed, live_failed + live_written,
                         options.live_replay_path.c_str());
            ok = false;
        }
        trained.env_steps = result.env_steps;
        trained.updates = result.updates;
        ok = write_training_outputs(options, result, Env::solved_return, !A::Policy::discrete, agent.hyper.max_grad_norm,
                                    run_title(Env::name, options.seed)) && ok;
        if (!options.graph_path.empty()) ok = write_graph(options, graph.svg, graph.minibatches_seen) && ok;
        return ok;
    }

    PlayedEpisode<Env>* first_episode() { return options.replay_path.empty() ? nullptr : &first; }

    bool after_evaluation(const EvalResult& eval) {
        bool ok = true;
        if constexpr (contract::has_svg_drawing<Env>::value)
            if (!options.replay_path.empty())
                ok = report_error(write_replay(options.replay_path, replay_frames(first), run_title(Env::name, options.seed)));
        if (!options.export_path.empty()) {
            const std::string origin = options.load_path.empty()
                ? "trained " + std::to_string(trained.env_steps) + " steps in " + std::to_string(trained.updates) + " updates"
                : "loaded from " + options.load_path;
            char evaluation[160];
            std::snprintf(evaluation, sizeof evaluation, "final evaluation over %d episodes: mean return %.1f (std %.1f), %s",
                          options.eval_episodes, eval.mean, eval.std, eval.mean >= Env::solved_return ? "solved" : "not solved");
            const std::string made_by = options.program + " --seed " + std::to_string(options.seed) + (options.preset.empty() ? "" : " --preset " + options.preset) +
                                        ", on " + Env::name + ": " + origin + ";\n   " + evaluation + ".";
            ok = report_error(ppo::write_file(options.export_path, policy_header(policy_export(agent, made_by)))) && ok;
        }
        return ok;
    }
};

// ---- --load of a preset's checkpoint, without --preset -------------------------------------------
// A checkpoint records its sizes (appendix A), and a preset's are not the program's (CleanRL's
// 64-64 tanh networks): so each preset's file registers itself here (its name, its environment,
// whether a checkpoint is of its sizes, its run), and --load alone of a checkpoint the program's
// own configuration cannot read runs the preset whose sizes it has. Sizes are all a checkpoint
// records: where two presets have the same (ppo_pendulum's cleanrl and rltools-tanh) and evaluate
// differently (their clip of the actions and the observations), --load asks which with --preset;
// where a preset has the program's own sizes (rltools, ppo_pendulum's), the program's reads it.
struct PresetEntry {
    const char* name;
    const char* env_name;
    bool (*fits)(const std::string& checkpoint);
    int (*run)(const Options& options);
    Hyperparameters (*hyper)();  // its configuration's: what an evaluation reads of them
};
std::vector<PresetEntry>& registered_presets();
struct RegisterPreset {
    explicit RegisterPreset(const PresetEntry& entry) { registered_presets().push_back(entry); }
};
#ifdef PPO_TOOLS_IMPLEMENTATION
std::vector<PresetEntry>& registered_presets() {
    static std::vector<PresetEntry> presets;
    return presets;
}
#endif
// The run of the registered preset of environment `env_name` whose sizes the checkpoint of
// options.load_path has, and its exit code: 2 if several have them and evaluate differently (they
// differ in the observations' normalization or clip, or the actions' clip: --preset must choose),
// -1 if none has them.
int run_preset_of_checkpoint(const Options& options, const char* env_name);
#ifdef PPO_TOOLS_IMPLEMENTATION
int run_preset_of_checkpoint(const Options& options, const char* env_name) {
    std::vector<const PresetEntry*> fitting;
    for (const PresetEntry& preset : registered_presets())
        if (std::strcmp(preset.env_name, env_name) == 0 && preset.fits(options.load_path)) fitting.push_back(&preset);
    if (fitting.empty()) return -1;
    std::sort(fitting.begin(), fitting.end(),  // by name: the same whatever order the linker ran the registrations in
              [](const PresetEntry* a, const PresetEntry* b) { return std::strcmp(a->name, b->name) < 0; });
    std::string names;
    bool alike = true;
    for (const PresetEntry* p : fitting) {
        const Hyperparameters a = fitting[0]->hyper(), b = p->hyper();
        alike = alike && a.normalize_observations == b.normalize_observations && a.obs_clip == b.obs_clip && a.scale_actions == b.scale_actions;
        names += std::string(names.empty() ? "" : " and ") + "--preset " + p->name;
    }
    if (!alike) {
        std::fprintf(stderr, "%s: --load %s: its sizes are those of %s, which evaluate differently: give the one that saved it\n",
                     options.program.c_str(), options.load_path.c_str(), names.c_str());
        return 2;
    }
    Options as_preset = options;
    as_preset.preset = fitting[0]->name;
    if (!options.quiet) std::printf("%s has the sizes of --preset %s: loaded as that\n", options.load_path.c_str(), fitting[0]->name);
    return fitting[0]->run(as_preset);
}
#endif

// --preset NAME: the registered preset of environment `env_name` by that name. `make run` links a
// program without its presets' trainers (it builds what the defaults need; README: The two
// commands), and such a program says how to build them in.
int run_preset(const Options& options, const char* env_name);
#ifdef PPO_TOOLS_IMPLEMENTATION
int run_preset(const Options& options, const char* env_name) {
    for (const PresetEntry& preset : registered_presets())
        if (std::strcmp(preset.env_name, env_name) == 0 && options.preset == preset.name) return preset.run(options);
    const std::string target = std::filesystem::path(options.program).filename().string();
    std::fprintf(stderr, "%s: --preset %s is not built into this %s (make run builds the program's own configuration alone): `make %s` builds it with its presets\n",
                 options.program.c_str(), options.preset.c_str(), target.c_str(), target.c_str());
    return 2;
}
#endif

// Does the checkpoint at `path` load, whole and checked, into an agent of shape S? (The reading is
// a plain function, compiled once: in each program's own file it cost most of its compile.)
bool checkpoint_loads(const std::string& path, const std::vector<std::uint32_t>& shape, int num_params, int obs_dim);
#ifdef PPO_TOOLS_IMPLEMENTATION
bool checkpoint_loads(const std::string& path, const std::vector<std::uint32_t>& shape, int num_params, int obs_dim) {
    CheckpointContents contents;
    return load_checkpoint(path, shape, num_params, obs_dim, contents).status == LoadStatus::Ok;
}
#endif
template <class S>
bool checkpoint_fits(const std::string& path) {
    using Model = typename S::Model;
    return checkpoint_loads(path, checkpoint_shape<Model>(), Model::num_params, Model::obs_dim);
}

// The programs' run: the configuration's checks, --set, --help (which needs its budget), --config,
// a preset's checkpoint given to --load alone, then ppo.hpp's run_shape with the Outputs above.
template <class Config>
int run(const Options& options) {
    const Hyperparameters programs = hyperparameters<Config>();
    Hyperparameters hyper = programs;
    const std::string refused = apply_settings(options.settings, hyper, !ModelOf<Config>::Policy::discrete, Config::num_envs * Config::num_steps);
    if (!refused.empty()) {
        std::fprintf(stderr, "%s: %s\n", options.program.c_str(), refused.c_str());
        return 2;
    }
    if (options.help) {
        print_usage(stdout, options.program.c_str(), options.presets, hyper.total_steps, Config::num_envs * Config::num_steps);
        return 0;
    }
    if (options.show_config) {
        print_config<Config>(options, hyper, programs);
        return 0;
    }
    if (!options.load_path.empty() && options.preset.empty() && !checkpoint_fits<ShapeOf<Config>>(options.load_path)) {
        const int exit_code = run_preset_of_checkpoint(options, Config::Env::name);
        if (exit_code >= 0) return exit_code;
    }
    return run_shape<ShapeOf<Config>, Outputs>(hyper, options);
}

}  // namespace ppo

#endif  // PPO_TOOLS_HPP
