#!/usr/bin/env bash
# make run builds what it runs: in a copy of the project, a clean `make run` trains the defaults
# without compiling the preset's trainer; that program, given --preset cleanrl, says how to build it
# in (exit 2); `make ppo_cartpole` then builds it and links it in; and `make run` with everything
# built relinks nothing.
# usage: tests/make_run_test.sh SOURCE_DIR
set -euo pipefail
src=$(cd "$1" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$src" && git ls-files -z 2>/dev/null | xargs -0 cp --parents -t "$work" 2>/dev/null) ||
  cp -r "$src/Makefile" "$src/ppo.hpp" "$src/ppo_cartpole.cpp" "$src/ppo_pendulum.cpp" "$src/tools" "$src/examples" "$work/"
cd "$work"
rm -rf build ppo_cartpole
fail() { echo "FAIL: $*"; exit 1; }
run=$(env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make run 2>&1) || fail "make run failed: $run"
echo "$run" | grep -q '^result env=CartPole-v1 seed=1 ' || fail "make run printed no result line"
[ ! -e build/prebuilt/cartpole_cleanrl.o ] || fail "make run compiled the preset's trainer"
set +e; said=$(./ppo_cartpole --preset cleanrl --steps 512 --quiet 2>&1); code=$?; set -e
[ "$code" = 2 ] || fail "--preset cleanrl without its trainer exited $code: $said"
echo "$said" | grep -q 'make ppo_cartpole' || fail "it did not say how to build the preset: $said"
env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s ppo_cartpole > /dev/null
./ppo_cartpole --preset cleanrl --steps 512 --quiet | grep -q '^result ' || fail "make ppo_cartpole did not link the preset in"
again=$(env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make run 2>&1)
! echo "$again" | grep -q -- '-o ppo_cartpole' || fail "make run relinked an up-to-date program: $again"
echo "make run built the defaults' program alone; make ppo_cartpole added the preset"
