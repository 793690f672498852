#!/usr/bin/env bash
# The main job, end to end: set up, build, start fovea-server on the real data sets (or the
# built-in phantoms when none can be fetched), stream the Colin27 brain (ch2) to the headless
# client with a fovea inside the brain, and leave the refining frames, the final frame,
# frames.json and a recording in out/. The server is stopped at the end.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

bash scripts/setup-deps.sh
data_args=(--data "$root/datasets")
dataset=ch2
fovea=60,120,90   # left hemisphere of ch2
if ! bash scripts/fetch-datasets.sh; then
    echo "demo: no real data could be fetched; serving the built-in phantoms" >&2
    data_args=()
    dataset=shepp-logan
    fovea=128,150,128
fi

build="${FOVEA_BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc)" --target fovea-server fovea-client

out="$root/out"
rm -rf "$out"
mkdir -p "$out"
source "$root/scripts/lib/server.sh"
trap 'kill "${server_pid:-}" 2>/dev/null || true' EXIT
start_server "$build" "$out/server.log" "${data_args[@]}"
port=$server_port
echo "demo: fovea-server on 127.0.0.1:$port"

# 10 Mbit/s, so the picture visibly refines from coarse to fine around the fovea.
"$build/client/fovea-client" --server "127.0.0.1:$port" --dataset "$dataset" --fovea "$fovea" \
    --size 512 --every 100ms --bandwidth 10M --emphasis gain=2,radius=25 \
    --record "$out/stream.fvs" --out "$out"

# The same stream from another side, no server needed: an oblique view of the recording and a
# turntable of the final volume about its up axis (turn_000.png … turn_007.png).
"$build/client/fovea-client" replay "$out/stream.fvs" --size 384 --view az=35,el=20 \
    --emphasis gain=2,radius=25 --turntable 8 --out "$out/oblique"

kill -TERM "$server_pid"
wait "$server_pid" || true
trap - EXIT
echo "demo: frames in $out ($(ls "$out"/frame_*.png 2>/dev/null | wc -l) refining frames + final.png)"
echo "demo: the oblique replay and a turntable in $out/oblique"
