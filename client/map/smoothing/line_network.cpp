// The smoothing's editable lines: see line_network.hpp.

#include "client/map/smoothing/line_network.hpp"

#include <algorithm>
#include <cmath>

#include "common/util/errors.hpp"

namespace fovea::client::map::smoothing {

LineNetwork::LineNetwork(const PlanarMap& input, const OriginalIndex& original,
                         double disc_radius_px)
    : m_input(input), m_segments(bounds_of(input, 2 * disc_radius_px), disc_radius_px) {
    build_vertices(original);
    build_regions();
}

void LineNetwork::build_vertices(const OriginalIndex& original) {
    const std::size_t n = m_input.lines.size();
    const GridFrame& frame = m_segments.frame();
    m_first.assign(n, none);
    m_end_points.assign(frame.cells(), {});
    for (std::uint32_t l = 0; l < n; ++l) {
        const Polyline& line = m_input.lines[l];
        std::uint32_t prev = none;
        for (std::size_t i = 0; i < line.size(); ++i) {
            const std::uint32_t id = new_vertex(line[i], l, original.distance2(l, line[i]), 0);
            link(prev, id);
            if (prev == none) m_first[l] = id;
            prev = id;
        }
        for (std::uint32_t v = m_first[l]; v != none && m_v[v].next != none; v = m_v[v].next)
            insert_segment(v);
        if (!line.empty()) {
            for (const Point2& e : {line.front(), line.back()})
                m_end_points[frame.index(frame.col(e.x), frame.row(e.y))].push_back(e);
        }
    }
}

void LineNetwork::build_regions() {
    m_line_regions.assign(m_input.lines.size(), {});
    for (std::uint32_t r = 0; r < m_input.regions.size(); ++r) {
        const Region& region = m_input.regions[r];
        m_area0.push_back(region_area(m_input, region));
        for (const LineRef& ref : region.boundary) {
            FOVEA_CHECK(ref.line < m_input.lines.size());
            auto& list = m_line_regions[ref.line];
            auto it =
                std::find_if(list.begin(), list.end(), [&](const auto& e) { return e.first == r; });
            if (it == list.end()) it = list.insert(list.end(), {r, 0});
            it->second += ref.reversed ? -1 : 1;
        }
    }
    m_area = m_area0;
}

bool LineNetwork::end_point_near(Point2 c, double reach) const {
    bool near = false;
    m_segments.frame().for_each_cell_of_box(c.x - reach, c.y - reach, c.x + reach, c.y + reach,
                                            [&](std::size_t cell) {
                                                for (const Point2& e : m_end_points[cell]) {
                                                    const double dx = e.x - c.x, dy = e.y - c.y;
                                                    if (dx * dx + dy * dy <= reach * reach)
                                                        near = true;
                                                }
                                            });
    return near;
}

std::uint32_t LineNetwork::new_vertex(Point2 p, std::uint32_t line, double d2, int stamp) {
    Vertex v;
    v.p = p;
    v.line = line;
    v.d2 = d2;
    v.stamp = stamp;
    m_v.push_back(v);
    return static_cast<std::uint32_t>(m_v.size() - 1);
}

void LineNetwork::link(std::uint32_t a, std::uint32_t b) {
    if (a != none) m_v[a].next = b;
    if (b != none) m_v[b].prev = a;
}

void LineNetwork::insert_segment(std::uint32_t s) {
    m_segments.insert(s, m_v[s].p, m_v[m_v[s].next].p);
}

void LineNetwork::erase_segment(std::uint32_t s) {
    m_segments.erase(s, m_v[s].p, m_v[m_v[s].next].p);
}

void LineNetwork::add_line_area_change(std::uint32_t l, double change) {
    for (const auto& [region, coef] : m_line_regions[l]) m_area[region] += coef * change;
}

double LineNetwork::line_energy(std::uint32_t l, const SmoothingParams& params) const {
    double e = 0;
    for (std::uint32_t v = m_first[l]; v != none; v = m_v[v].next) {
        const Vertex& x = m_v[v];
        if (x.prev == none || x.next == none) continue;
        e += vertex_energy(m_v[x.prev].p, x.p, m_v[x.next].p, x.d2, params);
    }
    return e;
}

PlanarMap LineNetwork::to_map() const {
    PlanarMap out = m_input;
    for (std::uint32_t l = 0; l < m_first.size(); ++l) {
        Polyline& line = out.lines[l];
        line.clear();
        for (std::uint32_t v = m_first[l]; v != none; v = m_v[v].next) line.push_back(m_v[v].p);
    }
    return out;
}

}  // namespace fovea::client::map::smoothing
