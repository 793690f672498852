#pragma once
// Topology-preserving line smoothing (DESIGN.md §5 step 3; thesis §4.3): remove the clutter a
// fisheye makes by lowering an energy of curvature plus distortion (distance from the
// fisheye image of the original line), through local sub-problems: in a small disc where at
// most two curves pass and cross at most once, replace their pieces by cubic Bézier curves
// with the same end points on the disc, chosen so the areas they cut from the disc are
// unchanged (also for open curves, §4.3.4); keep a replacement only if the energy drops and
// no constraint breaks:
//   (a) no two lines gain an intersection, no line crosses itself, existing crossings and
//       shared end points stay;
//   (b) the area of every region changes by at most γ (relative to its area before).
// Iterate until the energy stops falling (Fig. 4.12 plots energy against iteration).

#include <cstdint>
#include <vector>

#include "client/map/planar_map.hpp"

namespace fovea::client::map {

struct SmoothingParams {
    double gamma = 0.01;              ///< relative area tolerance per region, (0, 1)
    double disc_radius_px = 6;        ///< radius of a local sub-problem's disc, pixels, > 0
    double curvature_weight = 1;      ///< weight of the curvature term, >= 0
    double distortion_weight = 1;     ///< weight of the distortion term, >= 0
    int max_iterations = 30;          ///< passes over the whole map, >= 1
    double min_relative_drop = 1e-3;  ///< stop when a pass lowers the energy by less than this
    /// Once the energy stops falling with discs of a radius, the radius halves (down to this
    /// many pixels) and the passes go on: where the fisheye crowds curves together only small
    /// discs hold at most two of them. Equal to disc_radius_px: a single scale.
    double min_disc_radius_px = 1.5;
};

struct SmoothingReport {
    std::vector<double> energy;  ///< energy before the first pass, then after each pass
    int iterations = 0;          ///< passes run (energy.size() − 1)
    /// Local replacements put to the constraint checks (each lowers the energy; a disc tries
    /// at most a few combinations of its pieces' candidate curves).
    std::uint64_t attempted = 0;
    std::uint64_t accepted = 0;    ///< replacements kept
    double worst_area_change = 0;  ///< largest |ΔA| / A over the regions, recomputed at the end
    std::size_t vertices_before = 0, vertices_after = 0;  ///< summed over the lines
};

/// The energy of a map relative to `original` (the unsmoothed fisheye image), a discrete
/// ∫ (w_c κ² + w_d d²) ds summed over the lines: every interior vertex p_i of a line (its two
/// end points never move and count nothing) adds
///     w_c · θ_i² / ℓ_i  +  w_d · d_i² · ℓ_i,
/// where θ_i is the turning angle at p_i (radians, in [−π, π]), ℓ_i the mean length of its two
/// segments (pixels; at least 1e-9 in the first term) and d_i the distance from p_i to the
/// original polyline of the same line index (pixels). Both terms keep their value when a line
/// is resampled more finely, so a replacement is not rewarded for its vertex count. Units:
/// 1/px for the first term, px³ for the second; w_c = curvature_weight, w_d =
/// distortion_weight. `map` and `original` must have the same number of lines.
double smoothing_energy(const PlanarMap& map, const PlanarMap& original,
                        const SmoothingParams& params);

/// Smooths `input`; the result has the same lines (same count, same end points) and regions.
/// Deterministic: one thread, a fixed visiting order. Throws common::UsageError when a
/// parameter is out of its range. The new curves are sampled with segments of at most 1 px.
PlanarMap smooth_lines(const PlanarMap& input, const SmoothingParams& params,
                       SmoothingReport* report = nullptr);

}  // namespace fovea::client::map
