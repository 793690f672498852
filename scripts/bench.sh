#!/usr/bin/env bash
# Runs the benchmarks under tests/bench and prints their medians (repetitions: 5).
#   scripts/bench.sh [benchmark filter regex]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup-deps.sh"
bash "$root/scripts/fetch-datasets.sh"
build="${FOVEA_BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc)" --target bench_transform bench_server bench_render bench_oblique bench_map bench_e2e bench_bytes \
    bench_segment_index
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(date -u +%F)"
"$build/tests/bench/bench_transform" --benchmark_repetitions=5 \
    --benchmark_report_aggregates_only=true --benchmark_filter="${1:-.}" 2>&1 | grep -E "median|^-|Benchmark"
"$build/tests/bench/bench_server" --repetitions 3
"$build/tests/bench/bench_render" --repetitions 3 --plots "$root/out/bench"
"$build/tests/bench/bench_oblique" --repetitions 5 --plots "$root/out/bench"
"$build/tests/bench/bench_map" --out "$root/docs/figures/map"
"$build/tests/bench/bench_segment_index" --benchmark_repetitions=5 \
    --benchmark_report_aggregates_only=true 2>&1 | grep -E "median|^-|Benchmark"
"$build/tests/bench/bench_e2e" --repetitions 3
bash "$root/scripts/plot-bench.sh" "$root/out/bench" "$root/docs/figures" "$root/out/bench-e2e"
"$build/tests/bench/bench_bytes" --plots "$root/out/bench-bytes"
bash "$root/scripts/plot-bytes.sh" "$root/out/bench-bytes" "$root/docs/figures"
