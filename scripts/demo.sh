#!/usr/bin/env bash
# The main job, end to end on real data: set up, build, and foveate the Colin27 brain (ch2)
# around a point inside it at growing rates, leaving the slices and volumes in out/.
# (When fetching is impossible, FOVEA_DEMO_VOLUME=phantom:shepp-logan:256 runs on the phantom.)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

bash scripts/setup-deps.sh
volume="${FOVEA_DEMO_VOLUME:-}"
if [ -z "$volume" ]; then
    if bash scripts/fetch-datasets.sh; then
        volume="$root/datasets/ch2.nii.gz"
    else
        echo "demo: no real data could be fetched; using the built-in Shepp-Logan phantom" >&2
        volume="phantom:shepp-logan:256"
    fi
fi

build="${FOVEA_BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc)" --target fovea-tool
tool="$build/common/tool/fovea-tool"

out="$root/out"
mkdir -p "$out"
"$tool" info "$volume" | tee "$out/info.txt"
"$tool" transform "$volume" | tee "$out/transform.txt"
# A fovea in the left hemisphere of ch2 (voxel 60,120,90); the phantom's centre otherwise.
case "$volume" in
    phantom:*) fovea="128,128,128"; slice="z=128" ;;
    *) fovea="60,120,90"; slice="z=90" ;;
esac
for rate in 1 2 4 8; do
    "$tool" foveate "$volume" --fovea "$fovea" --rate "$rate" --slice "$slice" \
        --out "$out/slice_rate$rate.png" | tail -n 3
done
"$tool" foveate "$volume" --fovea "$fovea" --rate 4 --out "$out/foveated_rate4.nrrd" | tail -n 1
echo "demo: results in $out"
