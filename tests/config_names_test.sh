#!/bin/sh
# tools/check_config.sh, which the Makefile runs before compiling a program: every program's and
# preset's configuration passes it, and a constant that does not exist is refused, naming the
# nearest one: a misspelling (gama), CleanRL's name (learning_rate), one in a preset, and the second
# name of a line that sets two.
# usage: tests/config_names_test.sh SOURCE_DIR
set -eu
src=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
sh "$src/tools/check_config.sh" "$src/ppo_cartpole.cpp" "$src/ppo_pendulum.cpp" "$src/examples/ppo_acrobot.cpp" \
  "$src"/examples/prebuilt/*.cpp "$src/tests/bench_cartpole_64.cpp" || fail "a program's configuration was refused"
refused() {  # FILE SED-EXPRESSION NAME NEAREST
  sed "$2" "$src/$1" > "$work/copy.cpp"
  cmp -s "$src/$1" "$work/copy.cpp" && fail "$2 changed nothing in $1"
  if sh "$src/tools/check_config.sh" "$work/copy.cpp" 2> "$work/err"; then fail "$3 in $1 was not refused"; fi
  grep -q "error: $3 is not a constant of ppo::Defaults or ppo::ContinuousDefaults (ppo.hpp section 13): did you mean $4?" "$work/err" ||
    fail "$3 in $1: $(cat "$work/err")"
}
refused ppo_cartpole.cpp 's/ gae_lambda = 0.95; / gama = 0.5;       /' gama gamma
refused ppo_cartpole.cpp 's/ clip_range = 0.2; / learning_rate = 1e-6; /' learning_rate learning_rate_actor
refused ppo_pendulum.cpp 's/ update_epochs = 4; / update_epoch = 4;  /' update_epoch update_epochs
refused examples/prebuilt/pendulum_rltools.cpp 's/obs_clip = 1e9, reward_clip = 1e9/obs_clip = 1e9, reward_clp = 1e9/' reward_clp reward_clip
echo "every configuration's constants exist, and four that do not were refused"
