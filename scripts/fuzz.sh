#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang, ASan+UBSan) in build-fuzz/ and runs them.
#   scripts/fuzz.sh                    the long budget: 10^7 executions per target
#   scripts/fuzz.sh --smoke SECONDS    each target for SECONDS (scripts/test.sh uses 15)
#   scripts/fuzz.sh --seeds            rewrite the committed seed corpora (tests/fuzz/corpus)
#   scripts/fuzz.sh ... TARGET...      only these targets (fuzz_frame, fuzz_message, ...)
# Each run starts from the committed seeds and works in out/fuzz/TARGET (never in the
# committed corpus); a crash leaves its input in out/fuzz/crashes/ and fails the script. The
# summary (executions, coverage, crashes per target) goes to out/fuzz/summary.md.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

mode=long
seconds=0
targets=()
while [ $# -gt 0 ]; do
    case "$1" in
        --smoke) mode=smoke; seconds="${2:?--smoke needs SECONDS}"; shift 2 ;;
        --seeds) mode=seeds; shift ;;
        -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
        -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
        *) targets+=("$1"); shift ;;
    esac
done
all=(fuzz_frame fuzz_message fuzz_node_batch fuzz_tile_batch fuzz_recording fuzz_client_stream
     fuzz_volume fuzz_map_file)
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")

bash scripts/setup-deps.sh
build="${FOVEA_FUZZ_BUILD_DIR:-$root/build-fuzz}"
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DFOVEA_FUZZ=ON -DFOVEA_BUILD_TESTS=OFF -DFOVEA_BUILD_BENCH=OFF >/dev/null
if [ "$mode" = seeds ]; then
    # The generator uses the server's map pyramid, so it lives in the ordinary (gcc) build.
    main_build="${FOVEA_BUILD_DIR:-$root/build}"
    cmake -S "$root" -B "$main_build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
    cmake --build "$main_build" -j "$(nproc)" --target make_seeds
    rm -rf "$root/tests/fuzz/corpus"
    "$main_build/tests/make_seeds" "$root/tests/data/replay" "$root/tests/fuzz/corpus"
    exit 0
fi
cmake --build "$build" -j "$(nproc)" --target "${targets[@]}"

out="$root/out/fuzz"
mkdir -p "$out/crashes"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:allocator_may_return_null=1"
export LSAN_OPTIONS="suppressions=$root/tests/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# The file readers' targets write one file per input: in memory where the machine allows.
[ -w /dev/shm ] && export TMPDIR=/dev/shm
summary="$out/summary.md"
{
    echo "| target | executions | coverage (edges) | features | crashes |"
    echo "|---|---|---|---|---|"
} > "$summary"
failed=0
for t in "${targets[@]}"; do
    work="$out/$t"
    rm -rf "$work" "$out/crashes/$t-"*
    mkdir -p "$work"
    cp "$root/tests/fuzz/corpus/$t"/* "$work/" 2>/dev/null || true
    budget=(-runs=10000000)
    [ "$mode" = smoke ] && budget=(-max_total_time="$seconds")
    # 2 GiB of RSS and 512 MiB in one allocation: a reader that believes a header's size
    # fails here, as it would on a user's laptop.
    set +e
    "$build/tests/fuzz/$t" "${budget[@]}" -rss_limit_mb=2048 -malloc_limit_mb=512 -timeout=10 \
        -max_len=65536 -print_final_stats=1 -artifact_prefix="$out/crashes/$t-" "$work" \
        > "$out/$t.log" 2>&1
    rc=$?
    set -e
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$out/$t.log" | grep -o '[0-9]*$' || echo 0)
    cov=$(grep -o 'cov: [0-9]*' "$out/$t.log" | tail -1 | grep -o '[0-9]*' || echo 0)
    ft=$(grep -o 'ft: [0-9]*' "$out/$t.log" | tail -1 | grep -o '[0-9]*' || echo 0)
    crashes=$(ls "$out/crashes" | grep -c "^$t-" || true)
    echo "| $t | $execs | $cov | $ft | $crashes |" >> "$summary"
    if [ $rc -ne 0 ]; then
        failed=1
        echo "fuzz.sh: $t failed (exit $rc); its log: $out/$t.log" >&2
        grep -m 20 -E "ERROR|SUMMARY|runtime error|#[0-9]+ 0x" "$out/$t.log" >&2 || true
    else
        echo "fuzz.sh: $t: $execs executions, coverage $cov, no crash"
    fi
done
cat "$summary"
exit $failed
