#!/usr/bin/env bash
# Regenerates the ch2 oblique figure of docs/performance.md from a real stream: fovea-server on datasets/,
# the headless client to foveal rate 8 (recorded), then the recording replayed with the default
# renderer and with the exact leaf caster, side by side (oiiotool). The frame statistics
# (rays, visits) it prints are the figure's caption numbers.
#   scripts/figures.sh            writes docs/figures/ch2_oblique_default_exact.png
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
build="${FOVEA_BUILD_DIR:-$root/build}"
bash scripts/fetch-datasets.sh >/dev/null
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc)" --target fovea-server fovea-client
command -v oiiotool >/dev/null || { echo "figures.sh: oiiotool not found (scripts/setup-deps.sh)" >&2; exit 1; }

work=$(mktemp -d)
source "$root/scripts/lib/server.sh"
trap 'kill "${server_pid:-}" 2>/dev/null || true; rm -rf "$work"' EXIT
start_server "$build" "$work/server.log" --data "$root/datasets"
view=(--size 320 --view az=35,el=20 --emphasis on)
"$build/client/fovea-client" --server "127.0.0.1:$server_port" --dataset ch2 \
    --fovea 60,120,90 --until rate=8 --every 10s "${view[@]}" --record "$work/ch2.fvs" \
    --out "$work/stream" >/dev/null
"$build/client/fovea-client" replay "$work/ch2.fvs" "${view[@]}" --out "$work/default" >/dev/null
"$build/client/fovea-client" replay "$work/ch2.fvs" "${view[@]}" --renderer exact \
    --out "$work/exact" >/dev/null
for r in default exact; do
    echo "$r: $(grep -o '"\(rays\|visits\|nodes\|bytes\)": *[0-9]*' "$work/$r/frames.json" | tail -4 | tr '\n' ' ')"
done
oiiotool "$work/default/final.png" "$work/exact/final.png" --mosaic 2x1 \
    -o "$root/docs/figures/ch2_oblique_default_exact.png"
oiiotool "$work/default/final.png" "$work/exact/final.png" --diff 2>&1 |
    awk '/Mean error/ {print "mean difference " $4} /RMS error/ {printf "PSNR %.1f dB\n", -20 * log($4) / log(10)}' || true
echo "wrote docs/figures/ch2_oblique_default_exact.png"
