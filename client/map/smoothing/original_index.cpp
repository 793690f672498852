// The original-line index of the smoothing: see original_index.hpp.

#include "client/map/smoothing/original_index.hpp"

#include <algorithm>
#include <limits>

#include "client/map/geometry.hpp"

namespace fovea::client::map::smoothing {
namespace {

double dist2(Point2 a, Point2 b) {
    const double dx = a.x - b.x, dy = a.y - b.y;
    return dx * dx + dy * dy;
}

}  // namespace

OriginalIndex::OriginalIndex(const PlanarMap& original, double cell)
    : m_lines(&original.lines), m_frame(bounds_of(original, cell), cell) {
    struct Item {
        std::size_t cell;
        std::uint32_t line;
        std::uint32_t seg;
    };
    std::vector<Item> items;
    for (std::uint32_t l = 0; l < original.lines.size(); ++l) {
        const Polyline& line = original.lines[l];
        for (std::uint32_t s = 0; s + 1 < line.size(); ++s)
            m_frame.for_each_cell_of_segment(line[s], line[s + 1], [&](std::size_t c) {
                items.push_back({c, l, s});
            });
    }
    std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
        if (a.cell != b.cell) return a.cell < b.cell;
        if (a.line != b.line) return a.line < b.line;
        return a.seg < b.seg;
    });
    m_start.assign(m_frame.cells() + 1, 0);
    for (const Item& it : items) ++m_start[it.cell + 1];
    for (std::size_t c = 0; c < m_frame.cells(); ++c) m_start[c + 1] += m_start[c];
    m_entries.reserve(items.size());
    for (const Item& it : items) m_entries.push_back({it.line, it.seg});
}

// Inlined into distance2's ring loop, as it was when both lived in line_smoothing.cpp: out of
// line it cost the whole smoothing about 2 % more instructions (callgrind, Connecticut).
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

double OriginalIndex::distance2(std::uint32_t line, Point2 p) const {
    const Polyline& orig = (*m_lines)[line];
    if (orig.empty()) return 0;
    if (orig.size() == 1) return dist2(p, orig[0]);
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
void OriginalIndex::visit_ring(int ci, int cj, int k, F&& f) const {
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
