#!/bin/sh
# Two names of one new file through a bind mount: a folder mounted at a second path, --save
# FOLDER/new.ckpt --graph ALIAS/new.ckpt must be refused before training (exit 2), not write the
# graph over the agent. Run in a mount namespace of its own (unshare: as root, or as a user with
# user namespaces), so nothing outside the test sees the mount; skipped (77) where neither works.
# usage: tests/bind_mount_alias_test.sh PROGRAM
set -eu
program=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/real" "$work/alias"
if [ "$(id -u)" = 0 ]; then ns="unshare --mount"; else ns="unshare --mount --map-root-user"; fi
$ns true 2> /dev/null || { echo "no mount namespace here: skipped"; exit 77; }
status=0
$ns sh -c 'mount --bind "$1" "$2" && exec "$3" --steps 2048 --quiet --save "$1/new.ckpt" --graph "$2/new.ckpt"' \
  sh "$work/real" "$work/alias" "$program" > "$work/out" 2>&1 || status=$?
cat "$work/out"
[ "$status" = 2 ] || { echo "FAIL: exit status $status, not 2"; exit 1; }
grep -q -- "--save and --graph name the same file" "$work/out" || { echo "FAIL: not refused as one file"; exit 1; }
[ ! -e "$work/real/new.ckpt" ] || { echo "FAIL: something was written"; exit 1; }
echo "two names of one new file through a bind mount are refused"
