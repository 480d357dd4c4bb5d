#!/bin/sh
# tutorial/experiment.sh takes names and values literally or refuses them (issue 20): a value that
# would run a command through sed, an & that sed would expand, a name that is a pattern. Each is
# refused with exit 2 before anything is built, and nothing is run or changed.
# usage: tests/experiment_values_test.sh PROJECT_DIR
set -eu
cd "$1"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; cat "$dir/out.txt"; exit 1; }
before=$(cksum < ppo_cartpole.cpp)
for arg in "gamma=1;touch $dir/pwned #/e;#" 'gamma=0.9&' 'gamma=$(touch '"$dir"'/pwned2)' 'clip.range=0.1' 'gam*a=0.9' 'gamma=0.9 x'; do
  status=0
  tutorial/experiment.sh ppo_cartpole.cpp "$arg" > "$dir/out.txt" 2>&1 || status=$?
  [ "$status" = 2 ] || fail "'$arg': exit status $status, not 2"
  grep -q "not a value experiment.sh takes\|is not the name of a constant" "$dir/out.txt" || fail "'$arg': no reason given"
done
[ ! -e "$dir/pwned" ] && [ ! -e "$dir/pwned2" ] || fail "a value ran a command"
[ "$(cksum < ppo_cartpole.cpp)" = "$before" ] || fail "ppo_cartpole.cpp was changed"
echo "experiment.sh values: all checks passed"
