#!/usr/bin/env bash
# The "Use" block at the top of ppo.hpp is a complete program: cut out as it stands (the lines from
# `#include "ppo.hpp"` to the end of `int main`, without their comment marks), copied into an empty
# folder beside ppo.hpp alone (no tools/, nothing else of the project), built with the command the
# block gives, and run: it must train, evaluate and save, then load what it saved and evaluate it.
# usage: tests/use_block_test.sh SOURCE_DIR [CXX]
set -euo pipefail
src=$(cd "$1" && pwd)
cxx=${2:-g++}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
awk '/^\/\/     #include "ppo.hpp"/ { on = 1 } on { print } on && /^\/\/     }$/ { exit }' "$src/ppo.hpp" | sed 's|^//     ||; s|^//$||' > "$work/main.cpp"
grep -q '^int main' "$work/main.cpp" || { echo "no Use block with a main in ppo.hpp"; exit 1; }
build=$(sed -n 's|^// Build with  \(g++ [^(]*\)  (.*|\1|p' "$src/ppo.hpp")
[ -n "$build" ] || { echo "no 'Build with' command in ppo.hpp"; exit 1; }
cp "$src/ppo.hpp" "$work/"
(cd "$work" && ${build/g++/$cxx} -o main)
out=$(cd "$work" && ./main)
echo "$out"
# Two result lines: the training run's (it trained some steps) and the loaded agent's (none), with
# the same evaluation, since the agent is the one saved.
first=$(echo "$out" | grep '^result ' | sed -n 1p); second=$(echo "$out" | grep '^result ' | sed -n 2p)
case "$first" in "result env=CartPole-v1 seed=1 env_steps="[1-9]*) ;; *) echo "no training result line"; exit 1 ;; esac
case "$second" in "result env=CartPole-v1 seed=1 env_steps=0 "*) ;; *) echo "no result line of the loaded agent"; exit 1 ;; esac
echo "$out" | grep -q '^loaded cartpole.ckpt$' || { echo "the saved agent was not loaded"; exit 1; }
[ -f "$work/cartpole.ckpt" ] || { echo "nothing was saved"; exit 1; }
eval_of() { echo "$1" | sed 's/.*\(eval_mean=[^ ]* eval_std=[^ ]*\).*/\1/'; }
[ "$(eval_of "$first")" = "$(eval_of "$second")" ] || { echo "the loaded agent evaluates otherwise than the one saved"; exit 1; }
echo "the Use block builds beside ppo.hpp alone, trains, saves, loads and evaluates the same agent"
