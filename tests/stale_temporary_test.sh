#!/bin/sh
# A save killed before its rename (kill -9 during fsync) leaves its temporary,
# PATH.tmp-<pid>-<16 hex digits>; the next save of the same PATH removes it once its own rename has
# succeeded (issue 20), and nothing else: not a temporary whose writer runs (its pid alive, or its
# lock held), another output's, another user's, a link, a folder or a FIFO of such a name, a name
# of another pattern, an agent kept after a failed rename, the leftover of a name too long to be
# told from another output's. As the user nobody, in a folder of its own. Needs root, runuser and
# flock; skipped without them. usage: tests/stale_temporary_test.sh PPO_CARTPOLE
set -eu
program=$1
if [ "$(id -u)" != 0 ] || ! command -v runuser > /dev/null || ! command -v flock > /dev/null; then
  echo "skipped: needs root, runuser and flock"; exit 0
fi
dir=$(mktemp -d)
trap 'for f in live.pid locked; do if [ -s "$dir/$f" ]; then kill "$(cat "$dir/$f")" 2> /dev/null || true; fi; done; rm -rf "$dir"' EXIT
chown nobody "$dir"
fail() { echo "FAIL: $*"; ls -la "$dir"; cat "$dir/out.txt" 2> /dev/null || true; exit 1; }
as_nobody() { runuser -u nobody -- "$@"; }
cp "$program" "$dir/ppo_cartpole" && chmod 755 "$dir/ppo_cartpole"
save() { timeout 120 runuser -u nobody -- "$dir/ppo_cartpole" --steps 512 --eval-episodes 1 --quiet --save "$1" > "$dir/out.txt" 2>&1; }
# A pid no process has: a shell's own, once it has ended.
gone=$(as_nobody sh -c 'echo $$')
if kill -0 "$gone" 2> /dev/null; then fail "pid $gone still runs"; fi
d=0123456789abcdef
save "$dir/whole.bin" || fail "the first save"
# The leftover, a whole checkpoint, as a kill -9 during fsync leaves it.
as_nobody cp "$dir/whole.bin" "$dir/agent.bin.tmp-$gone-$d"
# A writer that runs (nobody's process, its pid in the name), and one that holds the lock though
# its pid is not seen here (as from another machine or pid namespace sharing the folder).
as_nobody sh -c "echo \$\$ > '$dir/live.pid'; exec sleep 300" &
as_nobody cp "$dir/whole.bin" "$dir/agent.bin.tmp-$gone-1111111111111111"
as_nobody flock "$dir/agent.bin.tmp-$gone-1111111111111111" sh -c "echo \$\$ > '$dir/locked'; exec sleep 300" &
for i in $(seq 200); do [ -s "$dir/live.pid" ] && [ -s "$dir/locked" ] && break; sleep 0.05; done
[ -s "$dir/live.pid" ] && [ -s "$dir/locked" ] || fail "the live writer or the lock holder did not start"
live=$(cat "$dir/live.pid")
as_nobody cp "$dir/whole.bin" "$dir/agent.bin.tmp-$live-$d"
kept="agent.bin.tmp-$live-$d agent.bin.tmp-$gone-1111111111111111"
# Names of other outputs, of another pattern, or not a regular file of nobody's.
for name in agent.bin2.tmp-$gone-$d xagent.bin.tmp-$gone-$d other.bin.tmp-$gone-$d agent.bin.tmp-$d \
    agent.bin.tmp-$gone-0123456789ABCDEF agent.bin.tmp-0$gone-$d agent.bin.tmp-$gone-0123456789abcde \
    agent.bin.tmp-$gone-${d}0 agent.bin.tmp--$d agent.bin.tmp-$gone$d agent.bin.kept-$d; do
  as_nobody cp "$dir/whole.bin" "$dir/$name"
  kept="$kept $name"
done
cp "$dir/whole.bin" "$dir/agent.bin.tmp-$gone-2222222222222222"  # root's
as_nobody sh -c "echo victim > '$dir/victim.txt'; ln -s victim.txt '$dir/agent.bin.tmp-$gone-3333333333333333'"
as_nobody mkdir "$dir/agent.bin.tmp-$gone-4444444444444444"
as_nobody mkfifo "$dir/agent.bin.tmp-$gone-5555555555555555"
kept="$kept agent.bin.tmp-$gone-2222222222222222 agent.bin.tmp-$gone-3333333333333333 agent.bin.tmp-$gone-4444444444444444"
kept="$kept agent.bin.tmp-$gone-5555555555555555 victim.txt"
# A name so long that its temporaries keep only its start, which another output may share.
long=$(printf '%0240d' 0)
long_leftover=$(printf '%.*s' $((255 - 5 - ${#gone} - 1 - 16)) "$long").tmp-$gone-$d
as_nobody cp "$dir/whole.bin" "$dir/$long_leftover"
kept="$kept $long_leftover"

save "$dir/agent.bin" || fail "the save after a leftover: exit $?"
[ -e "$dir/agent.bin.tmp-$gone-$d" ] && fail "the leftover of a save whose process is gone is still there"
for name in $kept; do [ -e "$dir/$name" ] || [ -L "$dir/$name" ] || fail "$name was removed"; done
[ "$(cat "$dir/victim.txt")" = victim ] || fail "the link's target was changed"
"$dir/ppo_cartpole" --load "$dir/agent.bin" --eval-episodes 1 --quiet > /dev/null 2>&1 || fail "agent.bin does not load"
save "$dir/$long" || fail "the save of a long name"
[ -e "$dir/$long_leftover" ] || fail "the leftover of a long name was removed"
echo "stale temporaries: all checks passed"
