#!/bin/sh
# --config prints the configuration a run uses: every constant of ppo::Defaults (and, for a Gaussian
# policy, ppo::ContinuousDefaults' own two) once, its value, and "default" or "changed"; a constant
# changed in the program's source (a copy rebuilt by tutorial/experiment.sh) says changed, with the
# default beside it, and one set to the default's value says default.
# usage: tests/config_flag_test.sh SOURCE_DIR CARTPOLE_BIN PENDULUM_BIN
set -eu
src=$1 cartpole=$2 pendulum=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
names() {  # the constants of ppo.hpp's struct $1
  awk -v s="$1" '$0 ~ ("^struct " s "( : Defaults)? [{]") { on = 1; next } on && /^};/ { exit }
    on && match($0, /static constexpr [^=]*=/) { t = substr($0, RSTART, RLENGTH - 1); sub(/ *$/, "", t); sub(/.* /, "", t); print t }' "$src/ppo.hpp"
}
"$cartpole" --config > "$work/cartpole" || fail "ppo_cartpole --config exited $?"
"$pendulum" --config > "$work/pendulum" || fail "ppo_pendulum --config exited $?"
for n in $(names Defaults); do
  [ "$(grep -c "^  $n  *[^ ]*  *\(default\|changed (default [^)]*)\)  *[a-zA-Z].*[^ ]$" "$work/cartpole")" = 1 ] || fail "ppo_cartpole --config: $n is not one line, with what it does"
  grep -q "^  $n " "$work/pendulum" || fail "ppo_pendulum --config: no $n"
done
for n in initial_log_std scale_actions; do
  grep -q "^  $n " "$work/pendulum" || fail "ppo_pendulum --config: no $n"
  grep -q "^  $n " "$work/cartpole" && fail "ppo_cartpole --config shows $n, a Gaussian policy's"
done
grep -q "^  learning_rate_actor  *0.001  *changed (default 0.00025)  " "$work/cartpole" || fail "learning_rate_actor: $(grep learning_rate_actor "$work/cartpole")"
# A copy of the program with gamma changed and clip_range set to its default's value.
BUILD_ONLY="$work/changed" "$src/tutorial/experiment.sh" ppo_cartpole.cpp gamma=0.5 clip_range=0.2 > /dev/null 2>&1 || fail "experiment.sh could not build the copy"
"$work/changed" --config > "$work/changed.txt"
grep -q "^  gamma  *0.5  *changed (default 0.99)  " "$work/changed.txt" || fail "gamma=0.5: $(grep gamma "$work/changed.txt")"
grep -q "^  clip_range  *0.2  *default  " "$work/changed.txt" || fail "clip_range=0.2: $(grep clip_range "$work/changed.txt")"
[ "$(grep -c " changed (default" "$work/changed.txt")" = "$(($(grep -c " changed (default" "$work/cartpole") + 1))" ] || fail "the copy changes more than gamma"
# --set: the value this run uses, beside the program's and the default.
"$cartpole" --set gamma=0.5 --set learning_rate_actor=2e-3 --config > "$work/set.txt"
grep -q "^  gamma  *0.5  *--set (the program's 0.99, default 0.99)  " "$work/set.txt" || fail "--set gamma=0.5: $(grep gamma "$work/set.txt")"
grep -q "^  learning_rate_actor  *0.002  *--set (the program's 0.001, default 0.00025)  " "$work/set.txt" ||
  fail "--set learning_rate_actor=2e-3: $(grep learning_rate_actor "$work/set.txt")"
[ "$(grep -c -- " --set (" "$work/set.txt")" = 2 ] || fail "--config shows more than the two --set"
echo "--config lists every constant once, and says which are changed, and which --set changed"
