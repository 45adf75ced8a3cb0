#!/bin/sh
# Peak RSS of `driftlab sf` against record length: the streamed path (--binary i32le from a file, --overlap 16),
# the same record held (--hold), and full overlap (streamed: only its estimator history). Orders 1-3, octave taus.
# Usage: scripts/sf-stream-rss.sh DRIFTLAB [SAMPLES...]   (default 1000000 10000000 100000000)
# Writes the records (4 bytes per sample, random int32 from /dev/urandom) to ${TMPDIR:-/tmp} and deletes them.
# Needs GNU time (/usr/bin/time -v).
set -eu
exe=$1
shift
[ $# -gt 0 ] || set -- 1000000 10000000 100000000
dir=$(mktemp -d "${TMPDIR:-/tmp}/sf-rss.XXXXXX")
trap 'rm -rf "$dir"' EXIT
rss() {  # peak RSS in MB, wall s
  /usr/bin/time -v "$exe" sf "$@" > "$dir/out.json" 2> "$dir/time.txt"
  kb=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$dir/time.txt")
  wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$dir/time.txt")
  printf '%8.1f MB %9s' "$(echo "$kb / 1024" | bc -l)" "$wall"
}
printf '%10s | %-22s | %-22s | %-22s | same\n' samples "streamed --overlap 16" "held --overlap 16" "full overlap (streamed)"
for n in "$@"; do
  head -c $((4 * n)) /dev/urandom > "$dir/rec.i32"
  set -- "$dir/rec.i32" --binary i32le --lsb 0.001 --rate 100 --orders 1,2,3
  printf '%10s | ' "$n"
  rss "$@" --overlap 16; cp "$dir/out.json" "$dir/streamed.json"; printf ' | '
  rss "$@" --overlap 16 --hold; printf ' | '
  if cmp -s "$dir/out.json" "$dir/streamed.json"; then same=yes; else same=NO; fi
  rss "$@"
  printf ' | %s\n' "$same"
  rm -f "$dir/rec.i32"
done
