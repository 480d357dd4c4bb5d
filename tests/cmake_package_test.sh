#!/usr/bin/env bash
# ppo.hpp as a CMake package: a tiny outside project (a configuration of its own, trained briefly)
# is configured, built and run three ways, linking ppo::ppo: add_subdirectory of this checkout;
# find_package(ppo CONFIG) after `cmake --install` to a temporary prefix; and FetchContent from
# this checkout (its git repository at HEAD). Each must print the same result line (timings aside),
# compile with -ffp-contract=off (ppo::ppo's usage requirement), and build nothing else of the
# project (no GoogleTest needed, no program of ours).
# usage: tests/cmake_package_test.sh SOURCE_DIR
set -euo pipefail
src=$(cd "$1" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
mkdir "$work/outside"
cat > "$work/outside/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.18)
project(outside CXX)
if(HOW STREQUAL "subdirectory")
  add_subdirectory(${PPO_SOURCE} ppo)
elseif(HOW STREQUAL "package")
  find_package(ppo 1.0 CONFIG REQUIRED)
elseif(HOW STREQUAL "fetch")
  include(FetchContent)
  FetchContent_Declare(ppo GIT_REPOSITORY ${PPO_SOURCE} GIT_TAG ${PPO_COMMIT})
  FetchContent_MakeAvailable(ppo)
endif()
add_executable(outside main.cpp)
target_link_libraries(outside PRIVATE ppo::ppo)
CMAKE
cat > "$work/outside/main.cpp" <<'CPP'
#include "ppo.hpp"
struct Small : ppo::Defaults {
    using Env = ppo::CartPole;
    using Policy = ppo::Categorical<2>;
    using Actor = ppo::Mlp<4, 2, ppo::Activation::Relu, 32>;
    using Critic = ppo::Mlp<4, 1, ppo::Activation::Relu, 32>;
    static constexpr long long total_steps = 2048;
};
int main() {
    ppo::RunOptions options;
    options.quiet = true;
    options.eval_episodes = 5;
    return ppo::run<Small>(options);
}
CPP
without_timings() { sed -E 's/ (train_seconds|rollout_us_per_step|update_us_per_sample)=[^ ]*//g'; }
commit=$(git -C "$src" rev-parse HEAD)
cmake -S "$src" -B "$work/ppo-build" -DPPO_BUILD_TESTS=OFF -DCMAKE_INSTALL_PREFIX="$work/prefix" > "$work/log" 2>&1 || { cat "$work/log"; fail "configuring the project to install it"; }
cmake --install "$work/ppo-build" > "$work/log" 2>&1 || { cat "$work/log"; fail "cmake --install"; }
[ -f "$work/prefix/include/ppo.hpp" ] || fail "the install has no include/ppo.hpp"
first=""
for how in subdirectory package fetch; do
  build="$work/build-$how"
  cmake -S "$work/outside" -B "$build" -DHOW=$how -DPPO_SOURCE="$src" -DPPO_COMMIT="$commit" \
    -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON > "$work/log" 2>&1 || { cat "$work/log"; fail "$how: configure"; }
  cmake --build "$build" > "$work/log" 2>&1 || { cat "$work/log"; fail "$how: build"; }
  grep -q -- "-ffp-contract=off" "$build/compile_commands.json" || fail "$how: main.cpp compiled without -ffp-contract=off"
  grep -q -- '"file": "[^"]*main.cpp"' "$build/compile_commands.json" || fail "$how: no main.cpp in compile_commands.json"
  [ "$(grep -c '"file"' "$build/compile_commands.json")" = 1 ] || fail "$how: it built more than main.cpp"
  line=$("$build/outside" | without_timings)
  case "$line" in "result env=CartPole-v1 seed=1 env_steps=2048 "*) ;; *) fail "$how: the result line is '$line'" ;; esac
  [ -z "$first" ] && first=$line
  [ "$line" = "$first" ] || fail "$how: '$line', not '$first'"
  echo "$how: $line"
done
echo "ppo::ppo works by add_subdirectory, find_package after install, and FetchContent"
