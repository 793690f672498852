#!/usr/bin/env bash
# Plots the render benchmark (thesis Fig. 2.10 a and c) from the data bench_render writes:
#   bench_render --plots DIR      writes DIR/render_vs_rate.dat and DIR/render_vs_width.dat
#   scripts/plot-bench.sh [DIR] [OUT]
# DIR defaults to out/bench, OUT to docs/figures; writes OUT/render_vs_rate.png and
# OUT/render_vs_width.png (log-scale milliseconds, one line per method), and, when
# bench_oblique --plots DIR wrote DIR/render_vs_angle.dat, OUT/render_vs_angle.png; and when
# bench_e2e wrote E2E/e2e.dat (E2E: the third argument, default out/bench-e2e),
# OUT/e2e_time_vs_bandwidth.png (issue 11). Needs gnuplot.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
data="${1:-$root/out/bench}"
out="${2:-$root/docs/figures}"
e2e="${3:-$root/out/bench-e2e}/e2e.dat"
if [[ ! -f "$data/render_vs_rate.dat" && ! -f "$data/render_vs_angle.dat" && ! -f "$e2e" ]]; then
    echo "plot-bench.sh: no data in $data or $e2e; run bench_render / bench_oblique --plots" \
         "$data or bench_e2e first" >&2
    exit 1
fi
if ! command -v gnuplot >/dev/null; then
    echo "plot-bench.sh: gnuplot not found (apt-get install gnuplot-nox)" >&2
    exit 1
fi
mkdir -p "$out"

if [[ -f "$data/render_vs_rate.dat" && -f "$data/render_vs_width.dat" ]]; then
# Colours follow the method, dash patterns the data set, in both figures.
gnuplot <<EOF
set terminal pngcairo size 900,700 enhanced font "sans,11"
set logscale y 10
set logscale x 2
set format y "10^{%L}"
set ylabel "render time per frame (ms)"
set grid xtics ytics mytics
set key below box maxrows 3
set style line 1 lc rgb "#1f77b4" lw 2 pt 7
set style line 2 lc rgb "#d62728" lw 2 pt 5
set style line 3 lc rgb "#2ca02c" lw 2 pt 9
set style line 4 lc rgb "#2ca02c" lw 1.5 pt 8 dt 3
set style line 11 lc rgb "#1f77b4" lw 2 pt 6 dt 2
set style line 12 lc rgb "#d62728" lw 2 pt 4 dt 2
set style line 13 lc rgb "#2ca02c" lw 2 pt 8 dt 2

set output "$out/render_vs_rate.png"
set title "Fig. 2.10 a: render time against the rate r_0 (view +x, 512 px image)"
set xlabel "rate r_0"
set xrange [0.8:40]
set xtics (1, 2, 4, 8, 16, 32)
rate="$data/render_vs_rate.dat"
sl="Shepp-Logan 256^3"
plot rate index 0 using 1:2 with linespoints ls 1 title "thick rays, ".sl, \
     rate index 0 using 1:3 with linespoints ls 2 title "straightforward, ".sl, \
     rate index 0 using 1:4 with linespoints ls 3 title "VolPack frame, ".sl, \
     rate index 1 using 1:2 with linespoints ls 11 title "thick rays, ch2", \
     rate index 1 using 1:3 with linespoints ls 12 title "straightforward, ch2", \
     rate index 1 using 1:4 with linespoints ls 13 title "VolPack frame, ch2"

set output "$out/render_vs_width.png"
set title "Fig. 2.10 c: render time against the data width n\\n(Shepp-Logan n^3, r_0 = 8, view +x, 512 px image)"
set xlabel "data width n (voxels per side)"
set xrange [50:650]
set xtics (64, 128, 256, 512)
width="$data/render_vs_width.dat"
plot width using 1:2 with linespoints ls 1 title "thick rays", \
     width using 1:3 with linespoints ls 2 title "straightforward", \
     width using 1:4 with linespoints ls 3 title "VolPack frame", \
     width using 1:5 with linespoints ls 4 title "VolPack preprocessing"
EOF
echo "wrote $out/render_vs_rate.png and $out/render_vs_width.png"
fi

# Fig. 2.10 b (issue 9), when bench_oblique --plots wrote its data.
angle="$data/render_vs_angle.dat"
if [[ -f "$angle" ]]; then
gnuplot <<EOF
set terminal pngcairo size 900,700 enhanced font "sans,11"
set logscale y 10
set format y "10^{%L}"
set ylabel "render time per frame (ms)"
set xlabel "viewing angle (degrees)"
set xrange [-5:95]
set xtics 0,15,90
set grid xtics ytics mytics
set key below box maxrows 3
set title "Fig. 2.10 b: render time against the viewing angle\\n(Shepp-Logan 512^3, r_0 = 8, 512 px image)"
set output "$out/render_vs_angle.png"
plot "$angle" index 0 using 2:3 with linespoints lc rgb "#1f77b4" lw 2 pt 7 title "default, azimuth", \
     "$angle" index 1 using 2:3 with linespoints lc rgb "#1f77b4" lw 2 pt 6 dt 2 title "default, elevation", \
     "$angle" index 0 using 2:4 with linespoints lc rgb "#ff7f0e" lw 2 pt 5 title "exact leaf caster, azimuth", \
     "$angle" index 1 using 2:4 with linespoints lc rgb "#ff7f0e" lw 2 pt 4 dt 2 title "exact leaf caster, elevation", \
     "$angle" index 0 using 2:5 with linespoints lc rgb "#2ca02c" lw 2 pt 9 title "VolPack, azimuth", \
     "$angle" index 1 using 2:5 with linespoints lc rgb "#2ca02c" lw 2 pt 8 dt 2 title "VolPack, elevation", \
     "$angle" index 0 using 2:6 with lines lc rgb "#7f7f7f" lw 1.5 dt 3 title "index-axis view, thick rays"
EOF
echo "wrote $out/render_vs_angle.png"
fi

# Issue 11: time to picture against the link, one panel a data set (bench_e2e's blocks, in the
# order it wrote them). Colours follow the method, solid the fovea-accurate picture, dashed the
# first one; (a) has only one picture.
if [[ -f "$e2e" ]]; then
mapfile -t sets < <(sed -n 's/^# set //p' "$e2e")
n=${#sets[@]}
{
cat <<EOF
set terminal pngcairo size $((420 * n + 60)),620 enhanced font "sans,11"
set output "$out/e2e_time_vs_bandwidth.png"
set logscale xy 10
set format y "10^{%L}"
set xrange [0.7:1500]
set xtics (1, 10, 100, 1000)
set xlabel "link (Mbit/s)"
set grid xtics ytics mytics
set key below box maxrows 5 font ",9" height 1
set xlabel offset 0,0.3
set multiplot layout 1,$n title "Start to picture on disk against the link (bench-e2e, medians)"
EOF
for i in "${!sets[@]}"; do
cat <<EOF
set title "${sets[$i]}"
set ylabel "$([[ $i == 0 ]] && echo 'time from start (ms)')"
plot "$e2e" index $i using 1:3 with linespoints lc rgb "#1f77b4" lw 2 pt 7 title "fovea, rate 8", \\
     "$e2e" index $i using 1:2 with linespoints lc rgb "#1f77b4" lw 1.5 pt 6 dt 2 title "fovea, first", \\
     "$e2e" index $i using 1:6 with linespoints lc rgb "#d62728" lw 2 pt 5 title "(a) zstd download", \\
     "$e2e" index $i using 1:8 with linespoints lc rgb "#2ca02c" lw 2 pt 9 title "(b) pyramid, 32^3 window exact", \\
     "$e2e" index $i using 1:7 with linespoints lc rgb "#2ca02c" lw 1.5 pt 8 dt 2 title "(b) pyramid, first"
EOF
done
echo "unset multiplot"
} | gnuplot
echo "wrote $out/e2e_time_vs_bandwidth.png"
fi
