#!/bin/sh
# An output in a sticky folder (as /tmp) that belongs to another user cannot be replaced: refused
# before training, not after (issue 20); and if it appears only during training, the trained agent
# is kept and the message says where. So is a file marked immutable or append-only. Needs root (to own the files) and runuser
# (to train as nobody); skipped without them. usage: tests/sticky_folder_test.sh PPO_CARTPOLE
set -eu
program=$1
if [ "$(id -u)" != 0 ] || ! command -v runuser > /dev/null; then echo "skipped: needs root and runuser"; exit 0; fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
chmod 1777 "$dir"
fail() { echo "FAIL: $*"; cat "$dir/out.txt" 2>/dev/null || true; exit 1; }
cp "$program" "$dir/ppo_cartpole" && chmod 755 "$dir/ppo_cartpole"
# 1. root's file in the sticky folder: refused before training, exit 2, the file untouched.
echo "root's" > "$dir/agent.bin"
if runuser -u nobody -- "$dir/ppo_cartpole" --steps 512 --eval-episodes 1 --quiet --save "$dir/agent.bin" > "$dir/out.txt" 2>&1; then
  fail "an output another user owns in a sticky folder was accepted"
fi
grep -q 'only its owner may replace it' "$dir/out.txt" || fail "no reason given"
grep -q 'result env=' "$dir/out.txt" && fail "it trained before refusing"
[ "$(cat "$dir/agent.bin")" = "root's" ] || fail "the file was changed"
rm "$dir/agent.bin"
# 2. The file appears during training (after the check): the rename fails, the agent is kept.
# The live replay, written after update 1, says that training has begun (the output itself may
# sit in a buffer: a sanitizer build is slow to fill it).
runuser -u nobody -- "$dir/ppo_cartpole" --steps 200000 --no-early-stop --eval-episodes 1 --save "$dir/agent.bin" \
  --live-replay "$dir/live.svg" > "$dir/out.txt" 2>&1 &
pid=$!
for i in $(seq 600); do [ -s "$dir/live.svg" ] && break; sleep 0.05; done
[ -s "$dir/live.svg" ] || fail "training did not begin (no live replay after 30 s)"
echo "root's" > "$dir/agent.bin"
status=0; wait $pid || status=$?
[ "$status" = 1 ] || fail "exit status $status, not 1"
kept=$(sed -n 's/.*what it holds is kept in \(.*\)$/\1/p' "$dir/out.txt")
[ -n "$kept" ] || fail "the message does not say where the agent was kept"
[ -f "$kept" ] || fail "the kept file $kept does not exist"
[ "$(cat "$dir/agent.bin")" = "root's" ] || fail "root's file was changed"
"$dir/ppo_cartpole" --load "$kept" --eval-episodes 1 --quiet > "$dir/load.txt" 2>&1 || fail "the kept agent does not load: $(cat "$dir/load.txt")"
# 3. Kept under a name of its own, which a later save of the same path does not take for a
# leftover temporary and remove.
case "$kept" in "$dir/agent.bin.kept-"*) ;; *) fail "kept as $kept, not as agent.bin.kept-..." ;; esac
rm "$dir/agent.bin"
runuser -u nobody -- "$dir/ppo_cartpole" --steps 512 --eval-episodes 1 --quiet --save "$dir/agent.bin" > "$dir/out.txt" 2>&1 \
  || fail "the save after root's file was gone"
[ -f "$kept" ] || fail "a later save removed the kept agent"
# 4. A file of nobody's marked immutable or append-only cannot be replaced either: refused before
# training, not after it (where the filesystem has the marks).
for mark in +i +a; do
  runuser -u nobody -- sh -c "echo nobody\'s > '$dir/marked.bin'"
  chattr "$mark" "$dir/marked.bin" 2> /dev/null || { rm -f "$dir/marked.bin"; echo "chattr $mark: not here, skipped"; continue; }
  status=0
  runuser -u nobody -- "$dir/ppo_cartpole" --steps 512 --eval-episodes 1 --quiet --save "$dir/marked.bin" > "$dir/out.txt" 2>&1 || status=$?
  chattr -i -a "$dir/marked.bin"
  [ "$status" = 2 ] || fail "chattr $mark: exit status $status, not 2"
  grep -q 'immutable or append-only' "$dir/out.txt" || fail "chattr $mark: no reason given"
  grep -q 'result env=' "$dir/out.txt" && fail "chattr $mark: it trained before refusing"
  rm -f "$dir/marked.bin"
done
echo "sticky folder: all checks passed"
