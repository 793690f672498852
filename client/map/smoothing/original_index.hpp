#pragma once
// The original (fisheye, unsmoothed) lines, indexed for the distortion term of the smoothing
// energy (thesis §4.3.1: the squared distance from a vertex to the original image of its own
// line). A static grid whose cells list their segments sorted by line, so a query for one
// line reads only that line's segments; a point far from its line (more than a few rings of
// cells) scans the whole line instead of ever wider rings.
//
// Internal to client/map (line_smoothing.cpp and its disc sub-problem).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "client/map/geometry.hpp"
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

// The query is in the header: the disc sub-problem calls it for every candidate vertex, and out
// of line (original_index.cpp) it made the whole smoothing about 4 % slower (bench_map,
// Connecticut). scan_cell is inlined into the ring loop for the same reason (callgrind: 2 %).
[[gnu::always_inline]] inline void OriginalIndex::scan_cell(std::size_t c, std::uint32_t line,
                                                            Point2 p, const Polyline& orig,
                                                            double& best) const {
    const Entry* begin = m_entries.data() + m_start[c];
    const Entry* end = m_entries.data() + m_start[c + 1];
    const Entry* it = std::lower_bound(begin, end, line,
                                       [](const Entry& e, std::uint32_t l) { return e.line < l; });
    for (; it != end && it->line == line; ++it)
        best = std::min(best, distance2_to_segment(p, orig[it->seg], orig[it->seg + 1]));
}

inline double OriginalIndex::distance2(std::uint32_t line, Point2 p) const {
    const Polyline& orig = (*m_lines)[line];
    if (orig.empty()) return 0;
    if (orig.size() == 1) {
        const double dx = p.x - orig[0].x, dy = p.y - orig[0].y;
        return dx * dx + dy * dy;
    }
    double best = std::numeric_limits<double>::infinity();
    const int ci = m_frame.col(p.x), cj = m_frame.row(p.y);
    const int rings = std::max(m_frame.nx(), m_frame.ny());
    for (int k = 0; k <= rings; ++k) {
        if (k > max_rings) {
            // Far from its original: scan the whole line rather than ever wider rings.
            for (std::size_t s = 0; s + 1 < orig.size(); ++s)
                best = std::min(best, distance2_to_segment(p, orig[s], orig[s + 1]));
            return best;
        }
        visit_ring(ci, cj, k, [&](std::size_t c) { scan_cell(c, line, p, orig, best); });
        // Cells of ring k + 1 lie at least k cells away from p.
        const double reach = k * m_frame.cell();
        if (best <= reach * reach) return best;
    }
    return best;
}

template <class F>
inline void OriginalIndex::visit_ring(int ci, int cj, int k, F&& f) const {
    const int nx = m_frame.nx(), ny = m_frame.ny();
    for (int j = cj - k; j <= cj + k; ++j) {
        if (j < 0 || j >= ny) continue;
        const bool edge_row = j == cj - k || j == cj + k;
        const int step = edge_row || k == 0 ? 1 : 2 * k;
        for (int i = ci - k; i <= ci + k; i += step)
            if (i >= 0 && i < nx) f(m_frame.index(i, j));
    }
}

}  // namespace fovea::client::map::smoothing
