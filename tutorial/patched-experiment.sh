#!/usr/bin/env bash
# tutorial/experiment.sh against a changed copy of ppo.hpp: one sed expression, applied to a copy
# in a temporary folder (the project's ppo.hpp stays as it is), then the copy's experiment.sh,
# which builds against the copy's ppo.hpp (with the copy's Makefile: the prebuilt trainers and the
# tools are compiled again from the changed header, which takes several seconds more).
#
#   tutorial/patched-experiment.sh 'SED-EXPRESSION' PROGRAM NAME=VALUE... [-- FLAGS]
#   tutorial/patched-experiment.sh 's/= step.terminated;/= step.terminated || step.truncated;/' ppo_pendulum.cpp
#
# Exit 2 if the expression changed nothing (a typo, or ppo.hpp moved on).
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
expression=$1; program=$2; shift 2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/tutorial" "$work/tests" "$work/examples" "$work/$(dirname "$program")"
cp "$here/ppo.hpp" "$here/Makefile" "$work/"
cp -r "$here/examples/prebuilt" "$work/examples/"
cp "$here/tutorial/experiment.sh" "$work/tutorial/experiment.sh"
cp "$here/tests/bench.sh" "$work/tests/bench.sh"
cp "$here/$program" "$work/$program"
sed -i -e "$expression" "$work/ppo.hpp"
if cmp -s "$here/ppo.hpp" "$work/ppo.hpp"; then
  echo "patched-experiment.sh: '$expression' changed nothing in ppo.hpp" >&2; exit 2
fi
# A patch may leave a parameter or a variable unused: the compiler's warnings about it are not the
# experiment's (WARNINGS=-w: the Makefile's flags without them).
WARNINGS=-w "$work/tutorial/experiment.sh" "$program" "$@"
