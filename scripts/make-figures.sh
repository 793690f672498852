#!/usr/bin/env bash
# Draws the README's "what a rate is" figures from our own programs:
#   docs/figures/rate_shells.png   the super-voxels of rate-1, 2 and 4 foveated volumes in 2-D,
#                                  from the definitions of docs/design.md (gnuplot)
#   docs/figures/ch2_rates.png     ch2 streamed by fovea-server to fovea-client --until rate=R
#                                  for R = 1, 2, 4, 8, 16 and the whole stream: the axial slice
#                                  through the fovea and the 3-D picture (oiiotool montage)
# Usage: scripts/make-figures.sh   (FOVEA_BUILD_DIR picks a build other than build/)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
build="${FOVEA_BUILD_DIR:-$root/build}"
for t in oiiotool gnuplot; do
    command -v "$t" >/dev/null || { echo "make-figures.sh: $t not found (scripts/setup-deps.sh)" >&2; exit 1; }
done
if [ ! -x "$build/server/fovea-server" ] || [ ! -x "$build/client/fovea-client" ]; then
    cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
    cmake --build "$build" -j "$(nproc)" --target fovea-server fovea-client
fi
bash scripts/fetch-datasets.sh >/dev/null
mkdir -p docs/figures
work=$(mktemp -d)
source "$root/scripts/lib/server.sh"
trap 'kill "${server_pid:-}" 2>/dev/null || true; rm -rf "$work"' EXIT

# 1. The diagram. A 2-D grid of 64 cells, L = 4 (level-0 blocks 16 cells wide), fovea at cell
# (21, 38). A node (l, p) refines the block of side b = 2^(L-l) at p; its foveal distance is
# rho = max_i |(p_i + 1/2) b - g_i| / b. The rate-r volume holds the nodes with rho_eff < r
# (rho_eff: the largest rho of the node and its ancestors); what is left are the leaves, the
# super-voxels, each one value. Their side is coloured: the finest near the fovea.
n=64 L=4 gx=21.5 gy=38.5
for r in 1 2 4; do
    awk -v n=$n -v L=$L -v gx=$gx -v gy=$gy -v r=$r '
        function rho(x, y, b,   dx, dy) { dx = (x + 0.5) * b - gx; dy = (y + 0.5) * b - gy
            dx = dx < 0 ? -dx : dx; dy = dy < 0 ? -dy : dy; return (dx > dy ? dx : dy) / b }
        # leaf(l, x, y, m): the block of level l at (x, y), m = rho_eff of its ancestors
        function leaf(l, x, y, m,   b, q, i, j) {
            b = 2 ^ (L - l)
            q = rho(x, y, b); if (q < m) q = m
            if (l < L && q < r) {
                for (i = 0; i < 2; i++) for (j = 0; j < 2; j++) leaf(l + 1, 2 * x + i, 2 * y + j, q)
            } else {
                # x, y centre, half widths, the log2 of the side for the colour
                printf "%g %g %g %g %d\n", (x + 0.5) * b, (y + 0.5) * b, b / 2, b / 2, L - l
            }
        }
        BEGIN { c = n / 2 ^ L; for (x = 0; x < c; x++) for (y = 0; y < c; y++) leaf(0, x, y, 0) }
    ' > "$work/shells_$r.dat"
done
gnuplot <<GP
set terminal pngcairo size 1500,540 font "DejaVu Sans,14"
set output "$root/docs/figures/rate_shells.png"
set multiplot layout 1,3 title "Super-voxels of the rate-r foveated volume (2-D, 64 cells, 4 levels); x = the fovea"
set size ratio -1
set xrange [0:$n]; set yrange [0:$n]
unset xtics; unset ytics; unset key
set cbrange [0:4]
set palette defined (0 "#fde725", 1 "#5ec962", 2 "#21918c", 3 "#3b528b", 4 "#440154")
set cbtics ("1" 0, "2" 1, "4" 2, "8" 3, "16" 4)
set cblabel "super-voxel side (cells)"
do for [r in "1 2 4"] {
    set title sprintf("rate %s", r)
    plot "$work/shells_".r.".dat" using 1:2:3:4:5 with boxxyerror fs solid 1.0 border lc rgb "white" lc palette, \
         "<echo $gx $gy" using 1:2 with points pt 2 ps 3 lw 3 lc rgb "red"
}
unset multiplot
GP

# 2. The data at those rates: ch2, the fovea in the left hemisphere.
start_server "$build" "$work/server.log" --data "$root/datasets"
fovea=60,120,90
rates=(1 2 4 8 16 all)   # all: the whole stream
for r in "${rates[@]}"; do
    until=rate=$r
    [ "$r" = all ] && until="done"
    "$build/client/fovea-client" --server "127.0.0.1:$server_port" --dataset ch2 --fovea $fovea \
        --until "$until" --every 100s --size 256 --view superior --slices --quiet \
        --out "$work/r$r" >/dev/null
    # nodes and bytes of the final frame, for the caption
    printf '%s: %s\n' "$r" "$(grep -o '"\(nodes\|bytes_wire\)": *[0-9]*' "$work/r$r/frames.json" | tail -2 | tr '\n' ' ')"
done
# Gray slices become RGB so the two rows share channels; the label font is DejaVu Sans
# (fonts-dejavu-core, which gnuplot-nox depends on).
font=/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf
rgb() { [ "$(oiiotool "$1" --echo '{TOP.nchannels}')" = 1 ] && echo 0,0,0 || echo R,G,B; }
slices=() pictures=()
for r in "${rates[@]}"; do
    label="rate $r"; [ "$r" = all ] && label="whole stream"
    s="$work/r$r/slice_axial_final.png" p="$work/r$r/final.png"
    oiiotool "$s" --ch "$(rgb "$s")" --resize 256x0 \
        --text:x=8:y=26:size=22:color=1,1,0:font="$font" "$label" -o "$work/s$r.png"
    oiiotool "$p" --ch "$(rgb "$p")" --resize 256x0 -o "$work/p$r.png"
    slices+=("$work/s$r.png") pictures+=("$work/p$r.png")
done
oiiotool "${slices[@]}" --mosaic:pad=4 ${#rates[@]}x1 -o "$work/row1.png"
oiiotool "${pictures[@]}" --mosaic:pad=4 ${#rates[@]}x1 -o "$work/row2.png"
oiiotool "$work/row1.png" "$work/row2.png" --mosaic:pad=4 1x2 -o "$root/docs/figures/ch2_rates.png"
echo "wrote docs/figures/rate_shells.png and docs/figures/ch2_rates.png"
