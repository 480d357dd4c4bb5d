#!/usr/bin/env bash
# Change constants of a program, build the copy, train it on several seeds, print the medians.
# The programs' hyperparameters are compile-time constants, so an experiment is a rebuild:
#
#   tutorial/experiment.sh ppo_cartpole.cpp clip_range=0.02
#   tutorial/experiment.sh ppo_cartpole.cpp update_epochs=10 num_minibatches=8 -- --no-early-stop
#   SEEDS="1 2 3" tutorial/experiment.sh ppo_pendulum.cpp normalize_observations=false
#   VERBOSE=1 tutorial/experiment.sh ppo_cartpole.cpp     (also every seed's result line)
#   CSV_DIR=/tmp/runs tutorial/experiment.sh ppo_cartpole.cpp   (also every seed's curve, seed_N.csv)
#   BUILD_ONLY=/tmp/changed tutorial/experiment.sh ppo_cartpole.cpp gamma=0.9   (build the copy there; run nothing)
#
# Each NAME=VALUE sets the constant NAME of the program's first configuration struct (the one
# the program trains by default): the value of its `static constexpr ... NAME = ...;` line, or, for a
# constant the struct does not list (it inherits ppo::Defaults'), a new line at the end of the
# struct. NAME must be a constant of ppo::Defaults or ppo::ContinuousDefaults (or `activation`, which
# ppo_cartpole.cpp lists), and VALUE is taken literally: a number, true, false, an arithmetic
# expression of numbers, or ppo::Activation::Relu / Tanh. Flags after -- go to every run. Nothing
# in the project changes: the copy lives in a temporary folder, and is built as `make` builds the
# program (the Makefile's experiment-build: the same flags, the prebuilt trainers and presets), so
# a change costs a rebuild of that one file. With no NAME=VALUE it measures the defaults.
set -eu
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
for change in ${changes[@]+"${changes[@]}"}; do
  case "$change" in *=*) ;; *) echo "experiment.sh: '$change' is not NAME=VALUE" >&2; exit 2 ;; esac
  name=${change%%=*}; value=${change#*=}
  if ! [[ "$name" =~ ^[a-z][a-z0-9_]*$ ]]; then
    echo "experiment.sh: '$name' is not the name of a constant" >&2; exit 2
  fi
  if ! [[ "$value" =~ ^([-+*/().0-9eE\ ]+|true|false|ppo::Activation::(Relu|Tanh|Identity))$ ]]; then
    echo "experiment.sh: '$value' (for $name) is not a value experiment.sh takes: a number, true, false or ppo::Activation::..." >&2; exit 2
  fi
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
# The Makefile's build of the program (its flags, -ffp-contract=off included: without it g++ fuses
# multiply-adds on this CPU and the copy trains differently from the program `make` builds).
# (A make of its own, two jobs at a time, whatever make runs this script: MAKEFLAGS unset.)
env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -C "$here" experiment-build EXPERIMENT_PROGRAM="$(basename "$program" .cpp)" \
  EXPERIMENT_SOURCE="$work/program.cpp" EXPERIMENT_OUTPUT="$work/program"
if [ -n "${BUILD_ONLY:-}" ]; then  # whole or not at all: copied beside it, then renamed
  cp "$work/program" "$BUILD_ONLY.tmp-$$" && mv -f "$BUILD_ONLY.tmp-$$" "$BUILD_ONLY" ||
    { rm -f "$BUILD_ONLY.tmp-$$"; echo "experiment.sh: cannot write BUILD_ONLY '$BUILD_ONLY'" >&2; exit 1; }
  exit 0
fi
echo "$program ${changes[*]-(defaults)} ${flags[*]-}"
"$here/tests/bench.sh" "$work/program" ${SEEDS:-1 2 3 4 5} -- ${flags[@]+"${flags[@]}"} | if [ -n "${VERBOSE:-}" ]; then cat; else tail -n 5; fi
