#!/usr/bin/env bash
# The same numbers on every build: both programs, built by `make` with several CXXFLAGS and both
# compilers (clang++ where present), and by CMake, train briefly; every result line (timings
# removed), every training curve (CSV, returns to 17 digits) and every saved agent (parameters and
# statistics, byte for byte) must be identical to the first build's. The result lines alone would
# hide a difference in the last bits: a sampled action changes only when a probability moves past
# the random draw, so a short run can print the same line while its weights differ. A mismatch
# names the build and what differs.
# usage: tests/same_numbers.sh SOURCE_DIR [CMAKE_CARTPOLE CMAKE_PENDULUM]
set -euo pipefail
src=$(cd "$1" && pwd)
cmake_cartpole=${2:-}
cmake_pendulum=${3:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# What each build runs: CartPole to solved (seed 2), the Pendulum defaults briefly, the tanh
# preset briefly (tanh goes through the portable tanh, relu does not), and CartPole's cleanrl
# preset briefly (its orthogonal initialization: Gram-Schmidt's sums and sqrt).
runs() {  # cartpole pendulum output_dir: prints the result lines, leaves curves and agents in output_dir
  local cartpole=$1 pendulum=$2 out=$3
  "$cartpole" --seed 2 --quiet --csv "$out/1.csv" --save "$out/1.ckpt"
  "$cartpole" --seed 3 --steps 8192 --no-early-stop --eval-episodes 20 --quiet --csv "$out/2.csv" --save "$out/2.ckpt"
  "$pendulum" --seed 1 --steps 12288 --eval-episodes 20 --quiet --csv "$out/3.csv" --save "$out/3.ckpt"
  "$pendulum" --preset rltools-tanh --seed 4 --steps 8192 --eval-episodes 5 --quiet --csv "$out/4.csv" --save "$out/4.ckpt"
  "$cartpole" --preset cleanrl --seed 5 --steps 2048 --eval-episodes 5 --quiet --csv "$out/5.csv" --save "$out/5.ckpt"
}
without_timings() { sed -E 's/ (train_seconds|rollout_us_per_step|update_us_per_sample)=[^ ]*//g'; }

builds=("g++|" "g++|-std=c++17 -O1" "g++|-std=c++17 -O2" "g++|-std=c++17 -O3")
if command -v clang++ >/dev/null 2>&1; then builds+=("clang++|" "clang++|-std=c++17 -O1"); fi

reference="" reference_name=""
failed=0
check() {  # name, output directory (results, *.csv, *.ckpt)
  local name=$1 out=$2
  if [ -z "$reference" ]; then
    reference=$out reference_name=$name
    echo "reference: $name"; sed 's/^/    /' "$out/results"
    return
  fi
  local differs=""
  for f in results 1.csv 2.csv 3.csv 4.csv 5.csv 1.ckpt 2.ckpt 3.ckpt 4.ckpt 5.ckpt; do
    cmp -s "$reference/$f" "$out/$f" || differs="$differs $f"
  done
  if [ -z "$differs" ]; then
    echo "same:      $name"
  else
    echo "DIFFERENT: $name (against $reference_name):$differs"
    diff "$reference/results" "$out/results" | sed 's/^/    /' || true
    failed=1
  fi
}

n=0
for build in "${builds[@]}"; do
  cxx=${build%%|*} flags=${build#*|}
  n=$((n + 1)); dir="$work/build$n"
  mkdir "$dir"
  cp "$src/ppo.hpp" "$src/ppo_cartpole.cpp" "$src/ppo_pendulum.cpp" "$src/Makefile" "$dir/"
  mkdir -p "$dir/examples" && cp -r "$src/examples/prebuilt" "$src/examples/acrobot.hpp" "$dir/examples/" && cp -r "$src/tools" "$dir/"
  if [ -n "$flags" ]; then
    make -s -C "$dir" -j 2 CXX="$cxx" CXXFLAGS="$flags" ppo_cartpole ppo_pendulum
    name="make CXX=$cxx CXXFLAGS='$flags'"
  else
    make -s -C "$dir" -j 2 CXX="$cxx" ppo_cartpole ppo_pendulum
    name="make CXX=$cxx (the Makefile's flags)"
  fi
  mkdir "$dir/out"
  runs "$dir/ppo_cartpole" "$dir/ppo_pendulum" "$dir/out" | without_timings > "$dir/out/results"
  check "$name" "$dir/out"
done
# Another CPU: an ARM64 build, run under qemu, where a cross compiler and qemu are installed
# (Debian: g++-aarch64-linux-gnu qemu-user; not needed otherwise, and about 45 s more).
if command -v aarch64-linux-gnu-g++ >/dev/null 2>&1 && command -v qemu-aarch64 >/dev/null 2>&1; then
  n=$((n + 1)); dir="$work/build$n"
  mkdir -p "$dir/out"
  cp "$src/ppo.hpp" "$src/ppo_cartpole.cpp" "$src/ppo_pendulum.cpp" "$src/Makefile" "$dir/"
  mkdir -p "$dir/examples" && cp -r "$src/examples/prebuilt" "$src/examples/acrobot.hpp" "$dir/examples/" && cp -r "$src/tools" "$dir/"
  make -s -C "$dir" -j 2 CXX=aarch64-linux-gnu-g++ CXXFLAGS="-std=c++17 -O3 -static" ppo_cartpole ppo_pendulum
  for program in ppo_cartpole ppo_pendulum; do
    mv "$dir/$program" "$dir/$program.arm64"
    printf '#!/bin/sh\nexec qemu-aarch64 "%s" "$@"\n' "$dir/$program.arm64" > "$dir/$program"
    chmod +x "$dir/$program"
  done
  runs "$dir/ppo_cartpole" "$dir/ppo_pendulum" "$dir/out" | without_timings > "$dir/out/results"
  check "ARM64: make CXX=aarch64-linux-gnu-g++ CXXFLAGS='-std=c++17 -O3 -static', under qemu" "$dir/out"
fi
if [ -n "$cmake_cartpole" ] && [ -n "$cmake_pendulum" ]; then
  mkdir "$work/cmake"
  runs "$cmake_cartpole" "$cmake_pendulum" "$work/cmake" | without_timings > "$work/cmake/results"
  check "the CMake build ($cmake_cartpole)" "$work/cmake"
  n=$((n + 1))
fi
if [ "$failed" -ne 0 ]; then echo "the builds disagree"; exit 1; fi
echo "all $n builds give the same results"
