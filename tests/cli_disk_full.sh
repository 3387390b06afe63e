#!/bin/sh
# ctest cli_disk_full: `moeps train` into a small tmpfs that fills up during the run. Each run must stop with
# exit code 1 and a message naming the file it could not write and "No space left on device", leave no *.tmp,
# and leave its last checkpoint usable: the run directory copied to a normal disk and continued with --resume
# finishes with the uninterrupted run's model.txt, steps.log and metrics.csv (apart from its seconds columns).
# The tmpfs sizes are chosen so that both kinds of failure happen: a checkpoint write (the largest single write)
# and an append to a log. Needs root (mount); exits 77 (ctest SKIP_RETURN_CODE) when not root or the mount fails.
# Usage: cli_disk_full.sh <moeps> <scratch directory>
set -u
MOEPS=$1
WORK=$2
MNT=$WORK/tmpfs

fail() {
  echo "FAILED: $*" >&2
  exit 1
}
if [ "$(id -u)" != 0 ]; then
  echo "not root: cannot mount a tmpfs; skipped"
  exit 77
fi
rm -rf "$WORK"
mkdir -p "$MNT" || fail "cannot create $MNT"
cleanup() { umount "$MNT" 2>/dev/null; }
trap cleanup EXIT
trap 'exit 1' INT TERM

ARGS="train --set preset=planar-reacher-small --set components=4 --seed 6 --quiet --no-pictures"
# metrics.csv without the columns whose header names "seconds" (wall clock).
no_seconds() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i ~ /seconds/) d[i] = 1 }
           { o = ""; for (i = 1; i <= NF; i++) if (!(i in d)) o = o (o == "" ? "" : ",") $i; print o }' "$1"
}

# shellcheck disable=SC2086
"$MOEPS" $ARGS --checkpoint-every 10 --out "$WORK/full" >"$WORK/full.out" 2>&1 || fail "uninterrupted run: $(cat "$WORK/full.out")"
no_seconds "$WORK/full/metrics.csv" >"$WORK/full.metrics"

checkpoint_failures=0
log_failures=0
for case in 96k:100 104k:100 128k:150 160k:10 256k:10; do
  size=${case%%:*}
  every=${case##*:}
  umount "$MNT" 2>/dev/null
  if ! mount -t tmpfs -o size="$size" tmpfs "$MNT"; then
    echo "mount -t tmpfs failed (no permission in this container?); skipped"
    exit 77
  fi
  run=$MNT/run
  # shellcheck disable=SC2086
  "$MOEPS" $ARGS --checkpoint-every "$every" --out "$run" >"$WORK/out.$size" 2>"$WORK/err.$size"
  rc=$?
  err=$(cat "$WORK/err.$size")
  [ "$rc" = 1 ] || fail "tmpfs $size: exit code $rc, expected 1 (a full disk): $err"
  file=$(printf '%s\n' "$err" | sed -n "s|.*\\($run/[a-z.]*\\): cannot be written: No space left on device.*|\\1|p" | head -n 1)
  [ -n "$file" ] || fail "tmpfs $size: the message does not name a file of the run and 'No space left on device': $err"
  case $file in
    */checkpoint.txt) checkpoint_failures=$((checkpoint_failures + 1)) ;;
    */metrics.csv | */steps.log) log_failures=$((log_failures + 1)) ;;
  esac
  leftovers=$(find "$run" -name '*.tmp')
  [ -z "$leftovers" ] || fail "tmpfs $size: files left behind: $leftovers"
  [ -f "$run/checkpoint.txt" ] || fail "tmpfs $size: no checkpoint.txt was written before the disk filled"
  it=$(sed -n 's/^iteration \([0-9]*\)$/\1/p' "$run/checkpoint.txt" | head -n 1)
  # Continue a copy on a normal disk.
  copy=$WORK/copy.$size
  cp -a "$run" "$copy" || fail "cannot copy $run"
  "$MOEPS" train --out "$copy" --resume --quiet --no-pictures >"$WORK/resume.$size" 2>&1 ||
    fail "tmpfs $size: resume of the copy failed: $(cat "$WORK/resume.$size")"
  cmp -s "$WORK/full/model.txt" "$copy/model.txt" || fail "tmpfs $size: model.txt after the resume differs"
  cmp -s "$WORK/full/steps.log" "$copy/steps.log" || fail "tmpfs $size: steps.log after the resume differs"
  no_seconds "$copy/metrics.csv" | cmp -s "$WORK/full.metrics" - ||
    fail "tmpfs $size: metrics.csv after the resume differs (apart from seconds)"
  echo "tmpfs $size, checkpoint every $every: stopped (exit 1) on ${file##*/}, checkpoint at iteration $it; resumed copy identical"
done
[ "$checkpoint_failures" -ge 1 ] || fail "no case filled the disk inside a checkpoint write (the sizes need adjusting)"
[ "$log_failures" -ge 1 ] || fail "no case filled the disk while appending to a log (the sizes need adjusting)"
echo "disk full: every run stopped with a clear error, left no *.tmp, and its last checkpoint resumed to the uninterrupted result"
