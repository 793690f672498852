#!/usr/bin/env bash
# The test command: installs what it needs, fetches the real data sets, builds, runs every test,
# then each fuzz target for 15 s from its seeds (scripts/fuzz.sh --smoke 15).
#   scripts/test.sh [ctest arguments...]          e.g. scripts/test.sh -L unit (no fuzzing)
#   scripts/test.sh --sanitize address,undefined  the whole suite under ASan+UBSan (build-address-undefined/)
#   scripts/test.sh --sanitize thread             the streaming tests under TSan (build-thread/)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

sanitize=""
if [ "${1:-}" = "--sanitize" ]; then
    sanitize="${2:?--sanitize needs a list, e.g. address,undefined or thread}"
    shift 2
fi

bash scripts/setup-deps.sh
bash scripts/fetch-datasets.sh

if [ -n "$sanitize" ]; then
    build="$root/build-${sanitize//,/-}"
    cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DFOVEA_SANITIZE="$sanitize" -DFOVEA_BUILD_BENCH=OFF >/dev/null
    targets=()
    # TSan: only what the streaming tests run (server sessions, client receive/render threads).
    if [ "$sanitize" = thread ] && [ $# -eq 0 ]; then
        targets=(--target fovea-server fovea-client test_streaming test_server_hardening
                 test_headless_client test_session_policy test_stream_builder)
    fi
    cmake --build "$build" -j "$(nproc)" "${targets[@]}"
    # Any report fails the test that caused it (the build also sets -fno-sanitize-recover).
    export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"
    export LSAN_OPTIONS="suppressions=$root/tests/fuzz/lsan.supp:print_suppressions=0"
    args=("$@")
    # TSan: the tests where threads meet (server sessions, client receive and render threads).
    if [ "$sanitize" = thread ] && [ ${#args[@]} -eq 0 ]; then
        args=(-R "Streaming|ServerProcessOptions|HeadlessClient|Replay|ServerHardening|AcceptBackoff|AddressCounter|BatchNodes|Coalesced|ControlQueue|Pacer|SessionClock|SessionPace|StreamBuilder")
    fi
    cd "$build"
    ctest --output-on-failure -j "$(nproc)" --timeout 900 "${args[@]}"
    exit
fi

build="${FOVEA_BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc)"
(cd "$build" && ctest --output-on-failure -j "$(nproc)" "$@")
# With ctest arguments a subset was asked for: no fuzzing then.
if [ $# -eq 0 ]; then
    bash scripts/fuzz.sh --smoke 15
fi
