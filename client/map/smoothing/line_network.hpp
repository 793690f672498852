#pragma once
// The state the line smoothing (thesis §4.3.2) edits: every line as a doubly linked chain of
// vertices, so a sub-problem's replacement splices in without moving the rest of the line;
// the current segments in a SegmentGrid (a segment's id is its start vertex); the line end
// points by cell, since no disc may hold one; and each region's area, kept up to date by the
// change each replacement makes to its boundary lines' shoelace sums.
//
// Also here: the energy of one vertex, which the pass driver sums over whole lines and the
// disc sub-problem over the window a replacement changes.
//
// Internal to client/map. Vertices are never removed: a replaced one is marked dead, and new
// ones are appended, so ids stay valid for the whole smoothing.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "client/map/line_smoothing.hpp"
#include "client/map/planar_map.hpp"
#include "client/map/smoothing/original_index.hpp"
#include "client/map/smoothing/segment_grid.hpp"

namespace fovea::client::map::smoothing {

/// No vertex: the prev of a line's first vertex, the next of its last.
inline constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

/// The energy of one interior vertex p between a and b (see smoothing_energy): its share of
/// ∫ w_c κ² ds, the squared turning angle over the mean length of its two segments, plus its
/// share of ∫ w_d d² ds, the squared distance `d2` (pixels²) to the original line times that
/// same length.
/// Inline: the pass and the disc sub-problem call it for every vertex they score.
inline double vertex_energy(Point2 a, Point2 p, Point2 b, double d2,
                            const SmoothingParams& params) {
    const Point2 e1{p.x - a.x, p.y - a.y};
    const Point2 e2{b.x - p.x, b.y - p.y};
    const double l1 = std::hypot(e1.x, e1.y);
    const double l2 = std::hypot(e2.x, e2.y);
    const double mean = (l1 + l2) / 2;
    double theta = 0;
    if (l1 > 0 && l2 > 0) theta = std::atan2(e1.x * e2.y - e1.y * e2.x, e1.x * e2.x + e1.y * e2.y);
    return params.curvature_weight * theta * theta / std::max(mean, 1e-9) +
           params.distortion_weight * d2 * mean;
}

struct Vertex {
    Point2 p;
    std::uint32_t prev = none;
    std::uint32_t next = none;
    std::uint32_t line = 0;
    double d2 = 0;  ///< squared distance to the original line
    int stamp = 0;  ///< the pass that last changed this vertex or its segments
    bool alive = true;
};

class LineNetwork {
  public:
    /// The lines and regions of `input` (which must outlive the network), the distance of each
    /// vertex to its original from `original`, and a segment grid with cells of
    /// `disc_radius_px` (> 0) over the map widened by two radii.
    LineNetwork(const PlanarMap& input, const OriginalIndex& original, double disc_radius_px);

    const PlanarMap& input() const { return m_input; }
    std::uint32_t line_count() const { return static_cast<std::uint32_t>(m_first.size()); }
    /// The first vertex of line `l` (none for an empty line).
    std::uint32_t first(std::uint32_t l) const { return m_first[l]; }
    const Vertex& vertex(std::uint32_t v) const { return m_v[v]; }
    Vertex& vertex(std::uint32_t v) { return m_v[v]; }
    const SegmentGrid& segments() const { return m_segments; }

    /// Whether some line end point lies within `reach` pixels of c (closed disc).
    bool end_point_near(Point2 c, double reach) const;

    /// Appends a vertex, unlinked, and returns its id.
    std::uint32_t new_vertex(Point2 p, std::uint32_t line, double d2, int stamp);
    /// Makes b follow a (either may be none).
    void link(std::uint32_t a, std::uint32_t b);
    /// Lists / unlists segment s → next(s) in the grid.
    void insert_segment(std::uint32_t s);
    void erase_segment(std::uint32_t s);

    /// The regions bounded by line `l`, each with how often the boundary walks it forwards
    /// minus backwards.
    const std::vector<std::pair<std::uint32_t, int>>& line_regions(std::uint32_t l) const {
        return m_line_regions[l];
    }
    /// A region's area before the smoothing and now (pixels², signed as region_area).
    double area0(std::uint32_t r) const { return m_area0[r]; }
    double area(std::uint32_t r) const { return m_area[r]; }
    /// Adds `change` times each coefficient to the areas of the regions line `l` bounds.
    void add_line_area_change(std::uint32_t l, double change);

    /// The energy of line `l` as it is now.
    double line_energy(std::uint32_t l, const SmoothingParams& params) const;

    /// The input with every line replaced by its current chain.
    PlanarMap to_map() const;

  private:
    void build_vertices(const OriginalIndex& original);
    void build_regions();

    const PlanarMap& m_input;
    std::vector<Vertex> m_v;
    std::vector<std::uint32_t> m_first;
    SegmentGrid m_segments;
    std::vector<std::vector<Point2>> m_end_points;  ///< per cell of the grid: line end points
    std::vector<std::vector<std::pair<std::uint32_t, int>>> m_line_regions;
    std::vector<double> m_area0;
    std::vector<double> m_area;
};

}  // namespace fovea::client::map::smoothing
