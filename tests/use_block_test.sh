#!/usr/bin/env bash
# The "Use" block at the top of ppo.hpp is a complete program: cut out as it stands (the lines from
# `#include "ppo.hpp"` to `int main`, without their comment marks), built with the command the
# block gives, and run briefly, it must train and print its result line.
# usage: tests/use_block_test.sh SOURCE_DIR [CXX]
set -euo pipefail
src=$(cd "$1" && pwd)
cxx=${2:-g++}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed -n '/^\/\/     #include "ppo.hpp"/,/^\/\/     int main/p' "$src/ppo.hpp" | sed 's|^//     ||; s|^//$||' > "$work/main.cpp"
grep -q '^int main' "$work/main.cpp" || { echo "no Use block with a main in ppo.hpp"; exit 1; }
build=$(sed -n 's|^// Build with  \(g++ [^(]*\)  (.*|\1|p' "$src/ppo.hpp")
[ -n "$build" ] || { echo "no 'Build with' command in ppo.hpp"; exit 1; }
(cd "$work" && ${build/g++/$cxx} -I"$src" -o main)
line=$("$work/main" --steps 2048 --quiet --eval-episodes 5)
echo "$line"
case "$line" in "result env=CartPole-v1 seed=1 env_steps=2048 "*) echo "the Use block builds and trains" ;; *) exit 1 ;; esac
