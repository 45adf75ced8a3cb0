#!/bin/sh
# Reproduces docs/results/: driftlab explain on the ADIS16405 recordings, every file and gyro axis.
#   scripts/reproduce-results.sh            (data from $DRIFTWATCH_DATA, default ../shared/data next to the
#                                            source tree, as CMakeLists.txt; a relative path is taken from it)
# Builds driftlab in ${BUILD_DIR:-build-results}, then writes docs/results/imu{1,2,3}_{x,y,z}/ (README.md,
# PNG plots, result.json) and docs/results/summary.md. The three files run in parallel (one thread each);
# about 2-3 CPU minutes per axis. IMUS="1" limits the files, RUNS=N sets the Monte Carlo runs (default 50).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
# Run from the source tree so that the default data path, and with it the input names the reports print,
# stay relative (../shared/data/...), not a machine path.
cd "$root"
data=${DRIFTWATCH_DATA:-../shared/data}/imudata-adis16405
build=${BUILD_DIR:-$root/build-results}
out=$root/docs/results
runs=${RUNS:-50}
[ -d "$data" ] || { echo "reproduce-results: no data folder $data (set DRIFTWATCH_DATA)" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "reproduce-results: gnuplot not found (Debian: gnuplot-nox)" >&2; exit 1; }
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DDRIFTWATCH_BENCH=OFF >/dev/null
cmake --build "$build" --target driftlab -j2 >/dev/null
for imu in ${IMUS:-1 2 3}; do
  (
    for axis in x y z; do
      dir=$out/imu${imu}_${axis}
      mkdir -p "$dir"
      echo "imu$imu gyro_$axis ..." >&2
      (cd "$root" && "$build/host-sim/driftlab" explain "$data/adis16405_imu$imu.csv.gz" --column "gyro_${axis}_dps" \
          --rate 100 --unit deg/s --runs "$runs" --seed 1 --threads 1 --report "docs/results/imu${imu}_${axis}" --json \
          > "$dir/result.json") || [ $? -eq 3 ]  # 3: results with a warning (the extended model's status misfit)
    done
  ) &
done
wait
python3 "$root/scripts/results-summary.py" "$out" > "$out/summary.md"
echo "wrote $out/summary.md and $out/imu*_*/" >&2
