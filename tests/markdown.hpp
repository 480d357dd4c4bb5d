// tests/markdown.hpp: the little of CommonMark that the tutorial's two checkers need, shared by
// tests/tutorial_test.cpp (quotes and commands exist) and tests/check_numbers.cpp (quoted runs
// give the quoted figures): lines, and fenced code blocks; and quoting for the shell they run.
// Standard C++ only.
#pragma once

#include <sstream>
#include <string>
#include <vector>

namespace markdown {

// A file's text as lines, without their '\n' (or "\r\n").
inline std::vector<std::string> split_lines(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        lines.push_back(line);
    }
    return lines;
}

inline std::string trim(const std::string& s) {
    const std::size_t b = s.find_first_not_of(" \t");
    if (b == std::string::npos) return "";
    const std::size_t e = s.find_last_not_of(" \t");
    return s.substr(b, e - b + 1);
}

inline bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// A fenced code block: ``` or ~~~ (three or more), indented at most 3 spaces, up to a closing run
// of the same character at least as long. Its content loses the opening fence's indentation.
struct Fence {
    int line = 0;                   // 1-based line of the opening fence
    std::string info;               // what follows the fence: "cpp file=ppo.hpp", "console check"
    std::vector<std::string> content;
    std::vector<int> content_lines; // the 1-based line of each content line
    bool closed = false;            // false: the file ended first
};

// If lines[i] opens a fenced block, reads the block into `fence`, leaves i on its closing line (or
// the last line) and returns true; otherwise returns false and leaves i alone.
inline bool read_fence(const std::vector<std::string>& lines, std::size_t& i, Fence& fence) {
    // Up to 3 blanks, then 3 or more ` or ~, then the info string. (Read by hand: std::regex
    // recursed once per character and overflowed the stack on a line of 100,000.)
    const std::string& line = lines[i];
    std::size_t indent = 0;
    while (indent < line.size() && indent < 4 && line[indent] == ' ') ++indent;
    if (indent > 3 || indent >= line.size() || (line[indent] != '`' && line[indent] != '~')) return false;
    std::size_t end = indent;
    while (end < line.size() && line[end] == line[indent]) ++end;
    if (end - indent < 3) return false;
    const std::string marker = line.substr(indent, end - indent), info = line.substr(end);
    // A backtick fence's info string may not contain a backtick (that is an inline code span).
    if (marker[0] == '`' && info.find('`') != std::string::npos) return false;
    fence = Fence{};
    fence.line = int(i) + 1;
    fence.info = trim(info);
    for (++i; i < lines.size(); ++i) {
        const std::string t = trim(lines[i]);
        if (t.size() >= marker.size() && t.find_first_not_of(marker[0]) == std::string::npos &&
            lines[i].find_first_not_of(' ') <= 3) { fence.closed = true; return true; }
        std::size_t k = 0;
        while (k < indent && k < lines[i].size() && lines[i][k] == ' ') ++k;
        fence.content.push_back(lines[i].substr(k));
        fence.content_lines.push_back(int(i) + 1);
    }
    i = lines.size() - 1;
    return true;
}

// One argument for sh: in single quotes, each ' written '\'' (the checkers run the commands the
// markdown quotes, and the programs with the arguments it gives).
inline std::string shell_quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

}  // namespace markdown
