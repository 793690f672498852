// The smoothing's uniform grids: see segment_grid.hpp.

#include "client/map/smoothing/segment_grid.hpp"

#include <algorithm>
#include <cmath>

namespace fovea::client::map::smoothing {

void Box::add(Point2 p) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
}

Box bounds_of(const PlanarMap& map, double margin) {
    Box box;
    for (const Polyline& line : map.lines)
        for (const Point2& p : line) box.add(p);
    if (box.x0 <= box.x1) {
        box.x0 -= margin;
        box.y0 -= margin;
        box.x1 += margin;
        box.y1 += margin;
    }
    return box;
}

GridFrame::GridFrame(Box bounds, double cell) {
    if (!(bounds.x0 <= bounds.x1)) bounds = Box{0, 0, 1, 1};
    const double w = std::max(bounds.x1 - bounds.x0, 1.0);
    const double h = std::max(bounds.y1 - bounds.y0, 1.0);
    m_cell = std::max({cell, std::sqrt(w * h / max_cells), 1e-3});
    m_x0 = bounds.x0;
    m_y0 = bounds.y0;
    m_nx = static_cast<int>(std::floor(w / m_cell)) + 1;
    m_ny = static_cast<int>(std::floor(h / m_cell)) + 1;
}

SegmentGrid::SegmentGrid(Box bounds, double cell)
    : m_frame(bounds, cell), m_cells(m_frame.cells()) {}

void SegmentGrid::insert(std::uint32_t id, Point2 a, Point2 b) {
    m_frame.for_each_cell_of_segment(a, b, [&](std::size_t c) { m_cells[c].push_back(id); });
}

void SegmentGrid::erase(std::uint32_t id, Point2 a, Point2 b) {
    m_frame.for_each_cell_of_segment(a, b, [&](std::size_t c) {
        auto& cell = m_cells[c];
        auto it = std::find(cell.begin(), cell.end(), id);
        if (it != cell.end()) {
            *it = cell.back();
            cell.pop_back();
        }
    });
}

std::vector<std::uint32_t> SegmentGrid::ids_in_box(double x0, double y0, double x1,
                                                   double y1) const {
    std::vector<std::uint32_t> ids;
    for_each_in_box(x0, y0, x1, y1, [&](std::uint32_t s) { ids.push_back(s); });
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    return ids;
}

}  // namespace fovea::client::map::smoothing
