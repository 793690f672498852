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
    double gamma = 0.01;            ///< relative area tolerance per region, (0, 1)
    double disc_radius_px = 6;      ///< radius of a local sub-problem's disc, pixels, > 0
    double curvature_weight = 1;    ///< weight of the curvature term, >= 0
    double distortion_weight = 1;   ///< weight of the distortion term, >= 0
    int max_iterations = 30;        ///< passes over the whole map, >= 1
    double min_relative_drop = 1e-3;  ///< stop when a pass lowers the energy by less than this
};

struct SmoothingReport {
    std::vector<double> energy;  ///< energy before the first pass, then after each pass
    int iterations = 0;
    std::uint64_t attempted = 0;  ///< local replacements tried
    std::uint64_t accepted = 0;
    double worst_area_change = 0;  ///< largest |ΔA| / A over the regions
    std::size_t vertices_before = 0, vertices_after = 0;
};

/// The energy of a map relative to `original` (the unsmoothed fisheye image).
double smoothing_energy(const PlanarMap& map, const PlanarMap& original,
                        const SmoothingParams& params);

/// Smooths `input`; the result has the same lines (same count, same end points) and regions.
PlanarMap smooth_lines(const PlanarMap& input, const SmoothingParams& params,
                       SmoothingReport* report = nullptr);

}  // namespace fovea::client::map
