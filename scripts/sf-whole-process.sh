#!/bin/sh
# Whole-process figures of `driftlab sf` against the numpy batch baseline (scripts/sf-numpy-baseline.py),
# measured in the same run: 10^7 i32le rate samples (white noise of rms 1000 counts plus a random walk and an
# offset, numpy seed 20261218), orders 1-3, octave taus; wall time (median of RUNS) and peak RSS.
# Then the same record as text (one integer per line) streamed with --overlap 16 at 10^6 and 10^7 samples.
# Usage: scripts/sf-whole-process.sh DRIFTLAB [RUNS]   (default 3). Needs /usr/bin/python3 with numpy and GNU
# time; writes ~200 MB to ${TMPDIR:-/tmp} and deletes it.
set -eu
exe=$1
runs=${2:-3}
here=$(dirname "$0")
dir=$(mktemp -d "${TMPDIR:-/tmp}/sf-whole.XXXXXX")
trap 'rm -rf "$dir"' EXIT
/usr/bin/python3 - "$dir" <<'PY'
import sys
import numpy as np
rng = np.random.default_rng(20261218)
for n, name in [(10**6, "1e6"), (10**7, "1e7")]:
    w = np.round(rng.normal(0, 1000, n) + np.cumsum(rng.normal(0, 1, n)) + 2500).astype("<i4")
    w.tofile(f"{sys.argv[1]}/r{name}.i32")
    np.savetxt(f"{sys.argv[1]}/r{name}.txt", w, fmt="%d")
PY
measure() {  # label, command...: median wall s and max RSS MB over $runs runs
  label=$1
  shift
  : > "$dir/walls"
  rss=0
  i=0
  while [ "$i" -lt "$runs" ]; do
    /usr/bin/time -f "%e %M" -o "$dir/t" "$@" > /dev/null
    read -r wall kb < "$dir/t"
    echo "$wall" >> "$dir/walls"
    [ "$kb" -gt "$rss" ] && rss=$kb
    i=$((i + 1))
  done
  med=$(sort -n "$dir/walls" | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
  printf '%-44s %8s s %8.1f MB\n' "$label" "$med" "$(echo "$rss / 1024" | bc -l)"
  echo "$med" > "$dir/last"
}
bin="$dir/r1e7.i32 --binary i32le --lsb 0.05 --rate 1000 --orders 1,2,3"
measure "numpy batch (sf-numpy-baseline.py)" /usr/bin/python3 "$here/sf-numpy-baseline.py" "$dir/r1e7.i32" 1000 0.05 3
np=$(cat "$dir/last")
# shellcheck disable=SC2086
measure "driftlab sf, default (full overlap)" "$exe" sf $bin
full=$(cat "$dir/last")
# shellcheck disable=SC2086
measure "driftlab sf --overlap 16" "$exe" sf $bin --overlap 16
p16=$(cat "$dir/last")
printf 'speed-up over numpy: default %.1fx, --overlap 16 %.1fx\n' "$(echo "$np / $full" | bc -l)" "$(echo "$np / $p16" | bc -l)"
for n in 1e6 1e7; do
  measure "text $n, --overlap 16 (streamed)" "$exe" sf "$dir/r$n.txt" --rate 1000 --overlap 16
  measure "text $n, --overlap 16 --hold" "$exe" sf "$dir/r$n.txt" --rate 1000 --overlap 16 --hold
done
