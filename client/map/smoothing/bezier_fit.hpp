#pragma once
// The area-preserving Bézier fit of the line smoothing (thesis §4.3.3, and §4.3.4 for open
// curves): a cubic Bézier curve from `in` to `out` on a disc's circle, leaving and arriving
// along given unit tangents, whose two handle lengths are chosen so that the polygon closed by
// the sampled curve and its chord has a given signed area — the area the old piece of line
// cut from the disc. The sampled polygon's area is bilinear in the two handle lengths (each
// sample is affine in them, and the α², β² terms are cross products of parallel vectors), so
// for a fixed sample count it is solved exactly: for a given α the area is affine in β; with
// α = β it is quadratic. The curve is sampled at uniform parameters, finely enough that no
// segment exceeds max_segment_px.
//
// Internal to client/map (the disc sub-problem makes its candidates with it).

#include <array>
#include <vector>

#include "client/map/planar_map.hpp"

namespace fovea::client::map::smoothing {

/// The longest segment a sampled Bézier curve may have (pixels): the lines are drawn as
/// polylines and the fisheye densifies to one pixel, so the smoothing keeps that resolution.
inline constexpr double max_segment_px = 1;
/// Fixed handle lengths tried besides the symmetric one, as fractions of the chord.
inline constexpr std::array<double, 2> handle_fractions{0.2, 0.4};
/// Largest handle length, as a multiple of the chord.
inline constexpr double max_handle_fraction = 2;
/// The handle modes fit_bezier takes: −1 symmetric (α = β), then k for α = handle_fractions[k]
/// times the chord.
inline constexpr int first_handle_mode = -1;
inline constexpr int handle_mode_end = static_cast<int>(handle_fractions.size());

/// Signed area (pixels², shoelace relative to c for precision) of the polygon `pts` closed by
/// the chord from the last point back to the first.
double closed_area(const std::vector<Point2>& pts, Point2 c);

/// The cubic Bézier from p0 to p3 with unit tangents t0 (leaving p0) and t1 (arriving at p3)
/// and handle lengths alpha, beta (pixels), sampled into `out` as n + 1 ≥ 2 points at uniform
/// parameters, the end points exact.
void sample_bezier(Point2 p0, Point2 p3, Point2 t0, Point2 t1, double alpha, double beta, int n,
                   std::vector<Point2>& out);

/// The longest segment of a polyline (pixels; 0 with fewer than two points).
double max_segment(const std::vector<Point2>& pts);

/// The two handle lengths of a fitted curve (pixels): p1 = in + alpha · t0, p2 = out − beta · t1.
struct BezierHandles {
    double alpha = 0;
    double beta = 0;
};

/// Fits one curve from `in` to `out` (their distance, the chord, > 1e-6 px) with unit tangents
/// t0, t1 and handle mode `mode` (see first_handle_mode) whose closed_area about `c` is
/// `target`, with handles in [0, max_handle_fraction · chord] and segments of at most
/// max_segment_px. Writes the samples (in first, out last) to `pts`, and the handles to
/// `handles` if given, and returns true; false when no such handles exist or the sampling does
/// not settle within four refinements.
bool fit_bezier(Point2 in, Point2 out, Point2 t0, Point2 t1, int mode, double target, Point2 c,
                std::vector<Point2>& pts, BezierHandles* handles = nullptr);

}  // namespace fovea::client::map::smoothing
