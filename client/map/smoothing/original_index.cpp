// The original-line index of the smoothing: see original_index.hpp.

#include "client/map/smoothing/original_index.hpp"

#include <algorithm>


namespace fovea::client::map::smoothing {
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

}  // namespace fovea::client::map::smoothing
