#!/usr/bin/env bash
# Plots PSNR against bytes received (issue 11, item 4) from the data bench_bytes writes:
#   bench_bytes --plots DIR    writes DIR/psnr_<set>.dat (fovea's modelled stream) and
#                              DIR/pyramid_<set>.dat (the multiscale pyramid, alternative (b))
#   scripts/plot-bytes.sh [DIR] [OUT]
# DIR defaults to out/bench-bytes, OUT to docs/figures; writes OUT/psnr_vs_bytes_<set>.png:
# the 32³ and 64³ windows round the fovea and the whole volume, fovea solid, the pyramid dashed,
# exact drawn at 99 dB. Needs gnuplot.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
data="${1:-$root/out/bench-bytes}"
out="${2:-$root/docs/figures}"
if ! ls "$data"/psnr_*.dat >/dev/null 2>&1; then
    echo "plot-bytes.sh: no psnr_*.dat in $data; run bench_bytes --plots $data first" >&2
    exit 1
fi
if ! command -v gnuplot >/dev/null; then
    echo "plot-bytes.sh: gnuplot not found (apt-get install gnuplot-nox)" >&2
    exit 1
fi
mkdir -p "$out"
for fovea in "$data"/psnr_*.dat; do
    set_name=$(basename "$fovea" .dat)
    set_name=${set_name#psnr_}
    pyramid="$data/pyramid_$set_name.dat"
    plots="'$fovea' using 1:2 with linespoints ls 1 title 'fovea, 32³ window', \
'$fovea' using 1:3 with linespoints ls 2 title 'fovea, 64³ window', \
'$fovea' using 1:4 with linespoints ls 3 title 'fovea, whole volume'"
    if [[ -f "$pyramid" ]]; then
        plots="$plots, '$pyramid' using 1:2 with linespoints ls 11 title 'pyramid (b), 32³ window', \
'$pyramid' using 1:3 with linespoints ls 12 title 'pyramid (b), 64³ window', \
'$pyramid' using 1:4 with linespoints ls 13 title 'pyramid (b), whole volume'"
    fi
    gnuplot <<EOF
set terminal pngcairo size 900,600 enhanced font "sans,11"
set output "$out/psnr_vs_bytes_$set_name.png"
set title "$set_name: PSNR of what has arrived against bytes received (99 dB = exact)"
set logscale x 10
set format x "10^{%L}"
set xlabel "bytes received"
set ylabel "PSNR (dB, 8-bit peak)"
set yrange [10:100]
set grid xtics ytics mxtics
set key below box maxrows 3
set style line 1 lc rgb "#1f77b4" lw 2 pt 7
set style line 2 lc rgb "#d62728" lw 2 pt 5
set style line 3 lc rgb "#2ca02c" lw 2 pt 9
set style line 11 lc rgb "#1f77b4" lw 2 pt 6 dt 2
set style line 12 lc rgb "#d62728" lw 2 pt 4 dt 2
set style line 13 lc rgb "#2ca02c" lw 2 pt 8 dt 2
plot $plots
EOF
    echo "wrote $out/psnr_vs_bytes_$set_name.png"
done
