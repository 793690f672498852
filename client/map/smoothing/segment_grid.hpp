#pragma once
// The uniform grids the line smoothing (thesis §4.3) queries: GridFrame maps the plane onto a
// grid of square cells, and SegmentGrid lists in every cell the ids of the segments that meet
// it, so "which segments can touch this box / this segment" reads a few cells instead of the
// whole map. Coordinates outside the frame fall into its border cells (clamped), which keeps
// every query conservative: two shapes that meet always share a cell.
//
// Internal to client/map: line_smoothing.cpp's pass, the original-line index and the disc
// sub-problem share these; nothing outside the smoothing sees them.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "client/map/planar_map.hpp"

namespace fovea::client::map::smoothing {

/// An axis-aligned box in pixels; empty (x0 > x1) until a point is added.
struct Box {
    double x0 = std::numeric_limits<double>::infinity();
    double y0 = std::numeric_limits<double>::infinity();
    double x1 = -std::numeric_limits<double>::infinity();
    double y1 = -std::numeric_limits<double>::infinity();
    void add(Point2 p);
};

/// The box of every vertex of `map`, widened by `margin` pixels on each side (empty if the map
/// has no vertex).
Box bounds_of(const PlanarMap& map, double margin);

/// A uniform grid of square cells over a box.
class GridFrame {
  public:
    /// At most this many cells: a larger box gets larger cells.
    static constexpr double max_cells = 4.0 * 1024 * 1024;

    GridFrame() = default;
    /// Cells of side `cell` pixels (> 0), or larger so that there are at most max_cells, and
    /// never below 1e-3 px. An empty box stands for the unit square.
    GridFrame(Box bounds, double cell);

    int nx() const { return m_nx; }
    int ny() const { return m_ny; }
    double cell() const { return m_cell; }
    std::size_t cells() const { return static_cast<std::size_t>(m_nx) * m_ny; }
    /// Column / row of a coordinate, clamped to the grid (NaN goes to 0).
    int col(double x) const { return clamp_index((x - m_x0) / m_cell, m_nx); }
    int row(double y) const { return clamp_index((y - m_y0) / m_cell, m_ny); }
    std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * m_nx + i; }

    /// Calls f(cell) for every cell whose square meets the box (clamped), row by row.
    template <class F>
    void for_each_cell_of_box(double x0, double y0, double x1, double y1, F&& f) const {
        const int i0 = col(x0), i1 = col(x1), j0 = row(y0), j1 = row(y1);
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) f(index(i, j));
    }

    /// Calls f(cell) for every cell the segment [a, b] meets, row by row, widened by a small
    /// margin so rounding in the row-by-row clipping never drops a cell.
    template <class F>
    void for_each_cell_of_segment(Point2 a, Point2 b, F&& f) const {
        constexpr double margin = 1e-6;
        const double ymin = std::min(a.y, b.y) - margin;
        const double ymax = std::max(a.y, b.y) + margin;
        const double xmin = std::min(a.x, b.x) - margin;
        const double xmax = std::max(a.x, b.x) + margin;
        const int j0 = row(ymin), j1 = row(ymax);
        const double dy = b.y - a.y;
        for (int j = j0; j <= j1; ++j) {
            // The segment's y range clipped to the row (border rows reach to infinity).
            const double band_lo = j == 0 ? ymin : m_y0 + j * m_cell;
            const double band_hi = j == m_ny - 1 ? ymax : m_y0 + (j + 1) * m_cell;
            const double lo = std::clamp(band_lo, ymin, ymax);
            const double hi = std::clamp(band_hi, ymin, ymax);
            double xa = xmin;
            double xb = xmax;
            if (dy != 0) {
                const double ta = (lo - a.y) / dy;
                const double tb = (hi - a.y) / dy;
                const double x_lo = a.x + ta * (b.x - a.x);
                const double x_hi = a.x + tb * (b.x - a.x);
                xa = std::clamp(std::min(x_lo, x_hi) - margin, xmin, xmax);
                xb = std::clamp(std::max(x_lo, x_hi) + margin, xmin, xmax);
            }
            const int i0 = col(xa), i1 = col(xb);
            for (int i = i0; i <= i1; ++i) f(index(i, j));
        }
    }

  private:
    static int clamp_index(double v, int n) {
        if (!(v > 0)) return 0;  // also NaN
        if (v >= n - 1) return n - 1;
        return static_cast<int>(v);
    }

    double m_x0 = 0;
    double m_y0 = 0;
    double m_cell = 1;
    int m_nx = 1;
    int m_ny = 1;
};

/// The segments of a changing set of lines, by cell: each cell lists the ids of the segments
/// that meet it, in insertion order except where an erase moved the last one into the gap.
/// The caller owns the geometry and passes a segment's end points to insert and erase. A
/// segment may be listed by several cells, so a query over several cells can see it twice.
class SegmentGrid {
  public:
    SegmentGrid() = default;
    /// A grid over `bounds` with cells of about `cell` pixels (see GridFrame).
    SegmentGrid(Box bounds, double cell);

    const GridFrame& frame() const { return m_frame; }
    /// The ids listed by one cell (an index from frame()).
    const std::vector<std::uint32_t>& cell(std::size_t c) const { return m_cells[c]; }

    /// Lists segment `id` = [a, b] in every cell it meets.
    void insert(std::uint32_t id, Point2 a, Point2 b);
    /// Removes segment `id`, inserted with the same end points, from every cell it meets.
    void erase(std::uint32_t id, Point2 a, Point2 b);

    /// Calls f(id) for every id listed by a cell that meets the box (with repeats).
    template <class F>
    void for_each_in_box(double x0, double y0, double x1, double y1, F&& f) const {
        m_frame.for_each_cell_of_box(x0, y0, x1, y1, [&](std::size_t c) {
            for (std::uint32_t s : m_cells[c]) f(s);
        });
    }

    /// Calls f(id) for every id listed by a cell that the segment [a, b] meets (with repeats).
    template <class F>
    void for_each_near_segment(Point2 a, Point2 b, F&& f) const {
        m_frame.for_each_cell_of_segment(a, b, [&](std::size_t c) {
            for (std::uint32_t s : m_cells[c]) f(s);
        });
    }

    /// The distinct ids, ascending, listed by the cells that meet the box: a superset of the
    /// segments that meet it.
    std::vector<std::uint32_t> ids_in_box(double x0, double y0, double x1, double y1) const;

  private:
    GridFrame m_frame;
    std::vector<std::vector<std::uint32_t>> m_cells;
};

}  // namespace fovea::client::map::smoothing
