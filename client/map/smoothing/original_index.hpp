#pragma once
// The original (fisheye, unsmoothed) lines, indexed for the distortion term of the smoothing
// energy (thesis §4.3.1: the squared distance from a vertex to the original image of its own
// line). A static grid whose cells list their segments sorted by line, so a query for one
// line reads only that line's segments; a point far from its line (more than a few rings of
// cells) scans the whole line instead of ever wider rings.
//
// Internal to client/map (line_smoothing.cpp and its disc sub-problem).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "client/map/planar_map.hpp"
#include "client/map/smoothing/segment_grid.hpp"

namespace fovea::client::map::smoothing {

class OriginalIndex {
  public:
    /// Rings of cells the nearest-segment search visits before it scans the line's segments.
    static constexpr int max_rings = 6;

    /// Indexes every segment of `original`, which must outlive the index; `cell` > 0 pixels.
    OriginalIndex(const PlanarMap& original, double cell);

    /// Squared distance (pixels²) from p to the original polyline of `line` (< the line
    /// count): 0 for an empty line, the distance to the point for a one-point line.
    double distance2(std::uint32_t line, Point2 p) const;

    const GridFrame& frame() const { return m_frame; }

  private:
    struct Entry {
        std::uint32_t line;
        std::uint32_t seg;
    };

    template <class F>
    void visit_ring(int ci, int cj, int k, F&& f) const;
    void scan_cell(std::size_t c, std::uint32_t line, Point2 p, const Polyline& orig,
                   double& best) const;

    const std::vector<Polyline>* m_lines;
    GridFrame m_frame;
    std::vector<std::size_t> m_start;
    std::vector<Entry> m_entries;
};

}  // namespace fovea::client::map::smoothing
