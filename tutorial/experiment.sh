#!/usr/bin/env bash
# Change constants of a program, build the copy, train it on several seeds, print the medians.
# The programs' hyperparameters are compile-time constants, so an experiment is a rebuild:
#
#   tutorial/experiment.sh ppo_cartpole.cpp clip_range=0.02
#   tutorial/experiment.sh ppo_cartpole.cpp update_epochs=10 num_minibatches=8 -- --no-early-stop
#   SEEDS="1 2 3" tutorial/experiment.sh ppo_pendulum.cpp normalize_observations=false
#   VERBOSE=1 tutorial/experiment.sh ppo_cartpole.cpp     (also every seed's result line)
#   CSV_DIR=/tmp/runs tutorial/experiment.sh ppo_cartpole.cpp   (also every seed's curve, seed_N.csv)
#
# Each NAME=VALUE replaces the value of `static constexpr ... NAME = ...;` in the program's first
# configuration struct (the defaults). Flags after -- go to every run. Nothing in the project
# changes: the copy lives in a temporary folder. With no NAME=VALUE it measures the defaults.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
program=$1; shift
changes=(); flags=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then shift; flags=("$@"); break; fi
  changes+=("$1"); shift
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here/$program" "$work/program.cpp"
for change in ${changes[@]+"${changes[@]}"}; do
  name=${change%%=*}; value=${change#*=}
  # Only inside the first config struct: from the top to the first line that is `};`.
  line=$(sed -n '0,/^};/p' "$work/program.cpp" | grep -E "static constexpr [a-z: ]+ $name = " || true)
  if [ -z "$line" ]; then
    echo "experiment.sh: no constant '$name' in the first configuration of $program" >&2; exit 2
  fi
  if echo "$line" | grep -Eq ', *[a-z_]+ = '; then
    echo "experiment.sh: '$name' shares its line with another constant in $program; edit it there" >&2; exit 2
  fi
  sed -E -i "0,/^};/ s/(static constexpr [a-z: ]+ $name = )[^;]*;/\1$value;/" "$work/program.cpp"
done
# The Makefile's flags, -ffp-contract=off included: without it g++ fuses multiply-adds on this CPU and
# the copy trains differently from the program `make` builds (measured: ppo_acrobot seed 3 solved in
# 92,160 steps built by make, stopped at 40,960 and missed the threshold built without it).
${CXX:-g++} -std=c++17 -O3 -march=native -fno-trapping-math -fno-math-errno -ffp-contract=off -I"$here" -o "$work/program" "$work/program.cpp"
echo "$program ${changes[*]-(defaults)} ${flags[*]-}"
"$here/tests/bench.sh" "$work/program" ${SEEDS:-1 2 3 4 5} -- ${flags[@]+"${flags[@]}"} | if [ -n "${VERBOSE:-}" ]; then cat; else tail -n 5; fi
