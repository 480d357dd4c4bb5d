#!/bin/sh
# tools/check_config.sh PROGRAM.cpp...: every constant a configuration sets must be one that exists.
#
# C++ cannot list a struct's members, so a misspelled constant (`gama = 0.5`) or one named as
# CleanRL names it (`learning_rate`) would compile as a new, unused constant and change nothing.
# The Makefile runs this on each program's source before compiling it: a configuration is a struct
# that derives from ppo::Defaults or ppo::ContinuousDefaults (or from a configuration before it in
# the file), and each `static constexpr TYPE NAME = ...` inside it must name a constant of
# ppo::Defaults or ppo::ContinuousDefaults (ppo.hpp section 13), or `activation`, the programs' one
# helper. Exit 1 with FILE:LINE, the name and the nearest known one; 0 if every name is known.
here=$(cd "$(dirname "$0")/.." && pwd)
status=0
for program in "$@"; do
  awk -v program="$program" '
    # The known names, from ppo.hpp: the constants of its two Defaults structs.
    FNR == NR {
      if ($0 ~ /^struct (Defaults|ContinuousDefaults)( : Defaults)? \{/) inside = 1
      else if (inside && $0 ~ /^};/) inside = 0
      else if (inside) collect($0, 0)
      next
    }
    # The program: its configurations, and the names each sets.
    {
      line = $0; sub(/\/\/.*/, "", line)
      if (depth == 0 && match(line, /^(template *<[^>]*> *)?struct [A-Za-z_][A-Za-z0-9_]* *:[^{]*\{/)) {
        header = substr(line, RSTART, RLENGTH); bases = header; sub(/^[^:]*:/, "", bases)
        is_config = bases ~ /Defaults/
        for (c in config) if (bases ~ ("(^|[^A-Za-z0-9_])" c "([^A-Za-z0-9_]|$)")) is_config = 1
        if (is_config) { name = header; sub(/^.*struct */, "", name); sub(/[ :].*$/, "", name); config[name] = 1; depth = 1; next }
      }
      if (depth > 0) {
        if (line ~ /^};/) { depth = 0; next }
        collect(line, FNR)
      }
    }
    # Every NAME of `static constexpr TYPE NAME = value[, NAME = value]...;` on a line.
    function collect(text, at,   rest, n, i, parts, name) {
      sub(/\/\/.*/, "", text)
      if (!match(text, /static constexpr [^=]*=/)) return
      rest = substr(text, RSTART + length("static constexpr "))  # TYPE NAME = value[, NAME = value]...;
      n = split(rest, parts, ",")
      for (i = 1; i <= n; ++i) {
        if (index(parts[i], "=") == 0) continue
        name = substr(parts[i], 1, index(parts[i], "=") - 1); sub(/ *$/, "", name)
        if (i == 1) sub(/^.* /, "", name)  # the first part: TYPE NAME
        else if (name !~ /^ *[a-z_][a-z0-9_]*$/) continue
        sub(/^ */, "", name)
        if (at == 0) known[name] = 1
        else if (!(name in known) && name != "activation") unknown(name, at)
      }
    }
    function unknown(name, at,   k, best, d, bestd) {
      bestd = 1e9
      for (k in known) { d = distance(name, k); if (d < bestd || (d == bestd && k < best)) { bestd = d; best = k } }
      printf "%s:%d: error: %s is not a constant of ppo::Defaults or ppo::ContinuousDefaults (ppo.hpp section 13): did you mean %s?\n", program, at, name, best > "/dev/stderr"
      bad = 1
    }
    function distance(a, b,   i, j, la, lb, d, cost, x) {  # Levenshtein
      la = length(a); lb = length(b)
      for (i = 0; i <= la; ++i) d[i, 0] = i
      for (j = 0; j <= lb; ++j) d[0, j] = j
      for (i = 1; i <= la; ++i)
        for (j = 1; j <= lb; ++j) {
          cost = substr(a, i, 1) == substr(b, j, 1) ? 0 : 1
          x = d[i - 1, j] + 1; if (d[i, j - 1] + 1 < x) x = d[i, j - 1] + 1; if (d[i - 1, j - 1] + cost < x) x = d[i - 1, j - 1] + cost
          d[i, j] = x
        }
      return d[la, lb]
    }
    END { exit bad }
  ' "$here/ppo.hpp" "$program" || status=1
done
exit $status
