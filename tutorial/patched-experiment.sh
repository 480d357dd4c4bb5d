#!/usr/bin/env bash
# tutorial/experiment.sh on a patched copy of ppo.hpp: for the experiments that change the header
# itself (chapter 7's "fix the seed's bug in a copy" exercises), without touching the project.
#
#   tutorial/patched-experiment.sh 'SED-EXPRESSION' PROGRAM NAME=VALUE... [-- FLAGS]
#
# Copies ppo.hpp, the program and the two scripts experiment.sh needs to a temporary folder, applies
# the sed expression to the copy's ppo.hpp (exit 2 if it changed nothing), then runs the copy's
# experiment.sh with the other arguments.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
expression=$1; program=$2; shift
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/tutorial" "$work/tests" "$work/$(dirname "$program")"
cp "$here/ppo.hpp" "$here/tutorial/experiment.sh" "$here/tests/bench.sh" "$work/"
mv "$work/experiment.sh" "$work/tutorial/"; mv "$work/bench.sh" "$work/tests/"
cp "$here/$program" "$work/$program"
sed -i -e "$expression" "$work/ppo.hpp"
if cmp -s "$here/ppo.hpp" "$work/ppo.hpp"; then
  echo "patched-experiment.sh: the expression changed nothing in ppo.hpp" >&2; exit 2
fi
"$work/tutorial/experiment.sh" "$@"
