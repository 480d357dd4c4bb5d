#!/bin/sh
# tutorial/experiment.sh takes names and values literally or refuses them (issue 20): a value that
# would run a command through sed, an & that sed would expand, a name that is a pattern; and a
# BUILD_ONLY that is not an output (a source file); patched-experiment.sh's sed commands that run,
# read or write, and a PROGRAM outside the project. Each is refused with exit 2 before anything is
# built, and nothing is run or changed.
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
# A run that fails (here a flag the program refuses, exit 2) fails the experiment with its status
# and says so, instead of printing medians of nothing.
status=0
SEEDS=1 tutorial/experiment.sh ppo_cartpole.cpp clip_range=0.1 -- --no-such-flag > "$dir/out.txt" 2>&1 || status=$?
[ "$status" = 2 ] || fail "a failing run: exit status $status, not the program's 2"
grep -q "failed (exit status 2)" "$dir/out.txt" || fail "a failing run: not said"
! grep -q "nan\|over 1 seeds" "$dir/out.txt" || fail "a failing run: medians printed"
# A value of the wrong kind (2.7 for an int, 2 for a bool), a constant given twice, and a comment
# that would hide the rest of the line are refused, exit 2, with the reason.
for case in "update_epochs=2.7|update_epochs is a whole number" "early_stop=2|early_stop is true or false" \
    "clip_range=0.1 clip_range=0.3|clip_range is given twice" "entropy_coef=0.01 /*|not a value experiment.sh takes" \
    "learning_rate_actor=*/ * 1|not a value experiment.sh takes"; do
  status=0
  # shellcheck disable=SC2086
  case ${case%|*} in
    *" "*[a-z]*=*) tutorial/experiment.sh ppo_cartpole.cpp ${case%|*} > "$dir/out.txt" 2>&1 || status=$? ;;
    *) tutorial/experiment.sh ppo_cartpole.cpp "${case%|*}" > "$dir/out.txt" 2>&1 || status=$? ;;
  esac
  [ "$status" = 2 ] || fail "'${case%|*}': exit status $status, not 2"
  grep -q "${case#*|}" "$dir/out.txt" || fail "'${case%|*}': not '${case#*|}'"
done
# The temporary folder's path is data: a TMPDIR with a ';' runs nothing, one with a space builds.
for tmp in "$dir/t;touch $dir/injected;#" "$dir/a b"; do
  mkdir -p "$tmp"
  status=0
  TMPDIR=$tmp BUILD_ONLY=$dir/built tutorial/experiment.sh ppo_cartpole.cpp gamma=0.9 -- --seed 2 > "$dir/out.txt" 2>&1 || status=$?
  [ "$status" = 0 ] || fail "TMPDIR='$tmp': exit status $status, not 0"
  [ ! -e "$dir/injected" ] || fail "TMPDIR='$tmp' ran a command"
  grep -q "the flags after -- (--seed 2) are not used" "$dir/out.txt" || fail "BUILD_ONLY with flags after --: not said"
  rm -f "$dir/built"
done
# BUILD_ONLY names an output: a source file there (cp wrote the binary over it), a folder, a link
# or a missing folder is refused before the build, exit 2, and nothing is changed.
mkdir "$dir/folder"
ln -s "$PWD/ppo_cartpole.cpp" "$dir/link"
for out in ppo_cartpole.cpp "$dir/folder" "$dir/link" "$dir/missing/program"; do
  status=0
  BUILD_ONLY=$out tutorial/experiment.sh ppo_cartpole.cpp gamma=0.9 > "$dir/out.txt" 2>&1 || status=$?
  [ "$status" = 2 ] || fail "BUILD_ONLY=$out: exit status $status, not 2"
  grep -q "is not a program built before\|does not exist" "$dir/out.txt" || fail "BUILD_ONLY=$out: no reason given"
done
[ -z "$(ls -A "$dir/folder")" ] || fail "something was written into the folder"
# tutorial/patched-experiment.sh: its sed expression may change the copies of ppo.hpp and
# examples/acrobot.hpp and nothing else (sed's e, r, w run a command, read or write a file), and
# PROGRAM must be one of the three (../ reached outside the copy). Each refused with exit 2,
# nothing run or written.
header=$(cksum < ppo.hpp) acrobot=$(cksum < examples/acrobot.hpp)
for case in "1s/.*/touch $dir\/pwned3/e|ppo_cartpole.cpp" "1w $dir/written|ppo_cartpole.cpp" \
    "1r /etc/hostname|ppo_cartpole.cpp" "s/a/b/|../../tmp/x.cpp" "s/a/b/w $dir/written2|ppo_cartpole.cpp"; do
  status=0
  tutorial/patched-experiment.sh "${case%|*}" "${case##*|}" > "$dir/out.txt" 2>&1 || status=$?
  [ "$status" = 2 ] || fail "patched-experiment.sh '${case%|*}' ${case##*|}: exit status $status, not 2"
  grep -q "did not take\|is none of" "$dir/out.txt" || fail "patched-experiment.sh '${case%|*}': no reason given"
done
status=0; tutorial/patched-experiment.sh 's/a/b/' > "$dir/out.txt" 2>&1 || status=$?
[ "$status" = 2 ] && grep -q usage "$dir/out.txt" || fail "patched-experiment.sh without PROGRAM: exit status $status, no usage"
[ ! -e "$dir/pwned3" ] && [ ! -e "$dir/written" ] && [ ! -e "$dir/written2" ] || fail "a sed expression ran a command or wrote a file"
[ "$(cksum < ppo.hpp)" = "$header" ] || fail "ppo.hpp was changed"
[ "$(cksum < examples/acrobot.hpp)" = "$acrobot" ] || fail "examples/acrobot.hpp was changed"
[ "$(cksum < ppo_cartpole.cpp)" = "$before" ] || fail "ppo_cartpole.cpp was changed"
echo "experiment.sh values: all checks passed"
