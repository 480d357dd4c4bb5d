#!/usr/bin/env bash
# Change constants of a program, train it on several seeds, print the medians:
#
#   tutorial/experiment.sh ppo_cartpole.cpp clip_range=0.02
#   tutorial/experiment.sh ppo_cartpole.cpp update_epochs=10 num_minibatches=8 -- --no-early-stop
#   SEEDS="1 2 3" tutorial/experiment.sh ppo_pendulum.cpp normalize_observations=false
#   VERBOSE=1 tutorial/experiment.sh ppo_cartpole.cpp     (also every seed's result line)
#   CSV_DIR=/tmp/runs tutorial/experiment.sh ppo_cartpole.cpp   (also every seed's curve, seed_N.csv)
#   BUILD_ONLY=/tmp/changed tutorial/experiment.sh ppo_cartpole.cpp gamma=0.9   (build the copy there; run nothing)
#
# Each NAME=VALUE sets the constant NAME of the program's first configuration struct (the one
# the program trains by default). NAME must be a constant of ppo::Defaults or
# ppo::ContinuousDefaults (or `activation`, which ppo_cartpole.cpp lists), and VALUE is taken
# literally: a number, true, false, an arithmetic expression of numbers, or ppo::Activation::Relu /
# Tanh; a whole number for a whole-number constant. Flags after -- go to every run.
#
# Two ways, the same numbers (tests/set_flag_test.sh): where no size changes (num_envs, num_steps,
# activation) and every value is a plain number, true or false, the program as `make` builds it
# runs with `--set NAME=VALUE` for each, and nothing is compiled. Otherwise, or with BUILD_ONLY,
# a copy of the program with the constants changed (the value of its `static constexpr ... NAME =
# ...;` line, or, for a constant the struct does not list, a new line at the end of the struct)
# is built as `make` builds the program (the Makefile's experiment-build: the same flags, the
# prebuilt trainers and presets), in a temporary folder: nothing in the project changes. With no
# NAME=VALUE it measures the defaults.
set -eu -o pipefail  # (pipefail: a run that fails fails the script, through the pipe to tail)
here=$(cd "$(dirname "$0")/.." && pwd)
program=$1; shift
changes=(); flags=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then shift; flags=("$@"); break; fi
  changes+=("$1"); shift
done
case "$program" in
  ppo_cartpole.cpp|ppo_pendulum.cpp|examples/ppo_acrobot.cpp) ;;
  *) echo "experiment.sh: '$program' is none of ppo_cartpole.cpp, ppo_pendulum.cpp, examples/ppo_acrobot.cpp" >&2; exit 2 ;;
esac
# BUILD_ONLY is an output: a program built before may be replaced, nothing else (cp would write
# the binary over a source file), and its folder must exist. Both are checked before the build.
if [ -n "${BUILD_ONLY:-}" ]; then
  if [ -e "$BUILD_ONLY" ] || [ -L "$BUILD_ONLY" ]; then
    if [ -L "$BUILD_ONLY" ] || [ ! -f "$BUILD_ONLY" ] || [ "$(head -c 4 "$BUILD_ONLY")" != $'\x7fELF' ]; then
      echo "experiment.sh: BUILD_ONLY '$BUILD_ONLY' exists and is not a program built before: it is not replaced" >&2; exit 2
    fi
  fi
  if [ ! -d "$(dirname "$BUILD_ONLY")" ]; then
    echo "experiment.sh: BUILD_ONLY '$BUILD_ONLY': the folder $(dirname "$BUILD_ONLY") does not exist" >&2; exit 2
  fi
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here/$program" "$work/program.cpp"
set_flags=(); by_set=yes; named=" "
for change in ${changes[@]+"${changes[@]}"}; do
  case "$change" in *=*) ;; *) echo "experiment.sh: '$change' is not NAME=VALUE" >&2; exit 2 ;; esac
  name=${change%%=*}; value=${change#*=}
  if ! [[ "$name" =~ ^[a-z][a-z0-9_]*$ ]]; then
    echo "experiment.sh: '$name' is not the name of a constant" >&2; exit 2
  fi
  if ! [[ "$value" =~ ^([-+*/().0-9eE\ ]+|true|false|ppo::Activation::(Relu|Tanh|Identity))$ ]] ||
     [[ "$value" == *"/*"* || "$value" == *"*/"* || "$value" == *"//"* ]]; then  # a comment would hide the rest of the line
    echo "experiment.sh: '$value' (for $name) is not a value experiment.sh takes: a number, true, false or ppo::Activation::..." >&2; exit 2
  fi
  case "$named" in *" $name "*) echo "experiment.sh: $name is given twice: which value was meant?" >&2; exit 2 ;; esac
  named="$named$name "
  # The constant's type, from the program's first struct or else from the defaults in ppo.hpp.
  # (The name is an identifier, checked above, so it is safe inside these patterns.)
  type=$(awk -v name="$name" '
    /^};/ { exit }
    match($0, "static constexpr [a-z: ]+ " name " = ") { t = substr($0, RSTART + 17, RLENGTH - 17 - length(name) - 4); print t; exit }' "$work/program.cpp")
  listed=yes
  if [ -z "$type" ]; then
    listed=""
    type=$(awk -v name="$name" '
      /^struct (Defaults|ContinuousDefaults)/ { inside = 1 }
      inside && /^};/ { inside = 0 }
      inside && match($0, "static constexpr [a-z: ]+ " name " = ") { t = substr($0, RSTART + 17, RLENGTH - 17 - length(name) - 4); print t; exit }' "$here/ppo.hpp")
  fi
  if [ -z "$type" ]; then
    if grep -Eq "constexpr [a-z: ]+ .*[ ,]$name = " <(sed -n '0,/^};/p' "$work/program.cpp"); then
      echo "experiment.sh: '$name' shares its line with another constant in $program; edit it there" >&2; exit 2
    fi
    echo "experiment.sh: no constant '$name' in the first configuration of $program or in ppo::Defaults" >&2; exit 2
  fi
  # The value must be of the constant's kind: C++ would make 2.7 an int 2, and 2 a bool true.
  case "$type" in
    int|"long long") [[ "$value" =~ ^-?[0-9]+$ ]] || { echo "experiment.sh: $name is a whole number ($type), not '$value'" >&2; exit 2; } ;;
    bool) [[ "$value" =~ ^(true|false)$ ]] || { echo "experiment.sh: $name is true or false, not '$value'" >&2; exit 2; } ;;
  esac
  # What --set takes: a name that is not a size, a plain number, true or false.
  case "$name" in num_envs|num_steps|activation) by_set="" ;; esac
  [[ "$value" =~ ^(-?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?|true|false)$ ]] || by_set=""
  set_flags+=(--set "$name=$value")
  # Replaced (or added) by plain string operations: the value is never read as a pattern.
  awk -v name="$name" -v value="$value" -v type="$type" -v listed="$listed" '
    done { print; next }
    listed && $0 ~ ("static constexpr " type " " name " = [^;]*;") {
      start = index($0, " " name " = ") + length(name) + 4; rest = substr($0, start); end = index(rest, ";")
      print substr($0, 1, start - 1) value substr(rest, end); done = 1; next }
    !listed && /^};/ { print "    static constexpr " type " " name " = " value ";  // tutorial/experiment.sh"; print; done = 1; next }
    { print }
    END { if (!done) exit 3 }' "$work/program.cpp" > "$work/changed.cpp" || {
    echo "experiment.sh: could not change '$name' in $program" >&2; exit 2; }
  mv "$work/changed.cpp" "$work/program.cpp"
done
# (A make of its own, two jobs at a time, whatever make runs this script: MAKEFLAGS unset.)
if [ -n "$by_set" ] && [ -z "${BUILD_ONLY:-}" ]; then
  binary=$(basename "$program" .cpp)
  env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -C "$here" "$binary"
  echo "$program ${changes[*]-(defaults)} ${flags[*]-}"
  "$here/tests/bench.sh" "$here/$binary" ${SEEDS:-1 2 3 4 5} -- ${set_flags[@]+"${set_flags[@]}"} ${flags[@]+"${flags[@]}"} |
    if [ -n "${VERBOSE:-}" ]; then cat; else tail -n 5; fi
  exit 0
fi
# The Makefile's build of the copy (its flags, -ffp-contract=off included: without it g++ fuses
# multiply-adds on this CPU and the copy trains differently from the program `make` builds). The
# paths go as data, in the environment, whatever characters the temporary folder's name holds.
env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL EXPERIMENT_SOURCE="$work/program.cpp" EXPERIMENT_OUTPUT="$work/program" \
  make -s -C "$here" experiment-build EXPERIMENT_PROGRAM="$(basename "$program" .cpp)"
if [ -n "${BUILD_ONLY:-}" ]; then  # whole or not at all: copied beside it, then renamed
  [ ${#flags[@]} -eq 0 ] || echo "experiment.sh: BUILD_ONLY builds and runs nothing: the flags after -- (${flags[*]}) are not used" >&2
  cp "$work/program" "$BUILD_ONLY.tmp-$$" && mv -f "$BUILD_ONLY.tmp-$$" "$BUILD_ONLY" ||
    { rm -f "$BUILD_ONLY.tmp-$$"; echo "experiment.sh: cannot write BUILD_ONLY '$BUILD_ONLY'" >&2; exit 1; }
  exit 0
fi
echo "$program ${changes[*]-(defaults)} ${flags[*]-}"
"$here/tests/bench.sh" "$work/program" ${SEEDS:-1 2 3 4 5} -- ${flags[@]+"${flags[@]}"} | if [ -n "${VERBOSE:-}" ]; then cat; else tail -n 5; fi
