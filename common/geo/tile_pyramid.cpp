#include "common/geo/tile_pyramid.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <unordered_map>

#include "common/geo/segment_predicates.hpp"
#include "common/util/errors.hpp"

namespace fovea::common::geo {

namespace {

struct Segment {
    GridPoint a, b;
    std::uint32_t line = 0;
    std::uint32_t index = 0;  // segment index within its line
};

// Two segments that meet only at one shared end point touch, they do not cross: that is how
// consecutive segments of a line, and lines at a junction, meet.
bool crosses(const Segment& s, const Segment& t) {
    if (!segments_intersect(s.a, s.b, t.a, t.b)) return false;
    const GridPoint* shared = nullptr;
    if (s.a == t.a || s.a == t.b) shared = &s.a;
    if (s.b == t.a || s.b == t.b) shared = shared ? nullptr : &s.b;
    if (!shared) return true;
    // They share exactly one end point: a crossing only when they also overlap along a line.
    const GridPoint& s_other = (*shared == s.a) ? s.b : s.a;
    const GridPoint& t_other = (*shared == t.a) ? t.b : t.a;
    return adjacent_segments_overlap(*shared, s_other, t_other);
}

// Every crossing pair's lines, through a uniform grid of cells over the segments' boxes.
std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> crossing_lines(
    const std::vector<std::vector<GridPoint>>& lines, std::size_t* count) {
    std::vector<Segment> segments;
    double total = 0;
    for (std::uint32_t l = 0; l < lines.size(); ++l) {
        for (std::uint32_t i = 0; i + 1 < lines[l].size(); ++i) {
            // A repeated point (quantisation can merge neighbours) is no segment at all.
            if (lines[l][i] == lines[l][i + 1]) continue;
            segments.push_back({lines[l][i], lines[l][i + 1], l, i});
            total += double(std::max(std::abs(lines[l][i].x - lines[l][i + 1].x),
                                     std::abs(lines[l][i].y - lines[l][i + 1].y)));
        }
    }
    // Cells a few typical segments wide: long segments land in several cells, which is fine;
    // sizing cells by the longest segment would put everything in one.
    const std::int64_t cell = std::max<std::int64_t>(
        1,
        static_cast<std::int64_t>(4 * total / double(std::max<std::size_t>(1, segments.size()))));
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    auto key = [](std::int64_t cx, std::int64_t cy) {
        return (std::uint64_t(cx) << 32) ^ std::uint64_t(std::uint32_t(cy));
    };
    for (std::uint32_t s = 0; s < segments.size(); ++s) {
        const auto& g = segments[s];
        for (std::int64_t cx = std::min(g.a.x, g.b.x) / cell; cx <= std::max(g.a.x, g.b.x) / cell;
             ++cx)
            for (std::int64_t cy = std::min(g.a.y, g.b.y) / cell;
                 cy <= std::max(g.a.y, g.b.y) / cell; ++cy)
                grid[key(cx, cy)].push_back(s);
    }
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> pairs;
    std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
    std::size_t n = 0;
    for (const auto& [k, members] : grid) {
        for (std::size_t i = 0; i < members.size(); ++i) {
            for (std::size_t j = i + 1; j < members.size(); ++j) {
                const Segment& s = segments[members[i]];
                const Segment& t = segments[members[j]];
                if (!crosses(s, t)) continue;
                const auto id = std::minmax(members[i], members[j]);
                if (!seen.insert(id).second) continue;
                ++n;
                ++pairs[std::minmax(s.line, t.line)];
            }
        }
    }
    if (count) *count = n;
    return pairs;
}

double distance_to_segment(const GridPoint& p, const GridPoint& a, const GridPoint& b) {
    const double dx = double(b.x - a.x), dy = double(b.y - a.y);
    const double len2 = dx * dx + dy * dy;
    double t = len2 > 0 ? (double(p.x - a.x) * dx + double(p.y - a.y) * dy) / len2 : 0;
    t = std::clamp(t, 0.0, 1.0);
    const double ex = double(a.x) + t * dx - double(p.x), ey = double(a.y) + t * dy - double(p.y);
    return std::sqrt(ex * ex + ey * ey);
}

// Douglas–Peucker over the vertices `keep` marks (end points stay); returns the new marks.
std::vector<bool> simplify(const std::vector<GridPoint>& points, const std::vector<bool>& keep,
                           double tolerance) {
    std::vector<std::uint32_t> idx;
    for (std::uint32_t i = 0; i < points.size(); ++i)
        if (keep[i]) idx.push_back(i);
    std::vector<bool> out(points.size(), false);
    if (idx.empty()) return out;
    out[idx.front()] = out[idx.back()] = true;
    std::vector<std::pair<std::size_t, std::size_t>> stack{{0, idx.size() - 1}};
    while (!stack.empty()) {
        const auto [lo, hi] = stack.back();
        stack.pop_back();
        if (hi <= lo + 1) continue;
        double worst = -1;
        std::size_t at = lo;
        for (std::size_t k = lo + 1; k < hi; ++k) {
            const double d = distance_to_segment(points[idx[k]], points[idx[lo]], points[idx[hi]]);
            if (d > worst) {
                worst = d;
                at = k;
            }
        }
        if (worst > tolerance) {
            out[idx[at]] = true;
            stack.push_back({lo, at});
            stack.push_back({at, hi});
        }
    }
    return out;
}

std::vector<GridPoint> select(const std::vector<GridPoint>& points, const std::vector<bool>& keep) {
    std::vector<GridPoint> out;
    for (std::size_t i = 0; i < points.size(); ++i)
        if (keep[i]) out.push_back(points[i]);
    return out;
}

}  // namespace

std::size_t count_crossings(const std::vector<std::vector<GridPoint>>& lines) {
    std::size_t n = 0;
    crossing_lines(lines, &n);
    return n;
}

TilePyramid TilePyramid::build(const MapData& map, const PyramidOptions& options) {
    if (map.arcs.empty()) throw FormatError("map has no arcs to tile");
    if (options.zooms < 1 || options.zooms > 16 || options.units_per_tile < 16) {
        throw UsageError("tile pyramid: zooms must be 1..16 and units_per_tile >= 16");
    }
    // The crossing checks are exact only on a grid within the predicates' bound.
    if (options.units_per_tile > (max_exact_integer >> (options.zooms - 1)))
        throw UsageError("tile pyramid: units_per_tile << (zooms - 1) must stay below 2^62");
    TilePyramid p;
    p.m_map = map;
    p.m_options = options;
    double w = 180, e = -180, s = 90, n = -90;
    for (const auto& arc : map.arcs)
        for (const auto& q : arc) {
            w = std::min(w, q.lon);
            e = std::max(e, q.lon);
            s = std::min(s, q.lat);
            n = std::max(n, q.lat);
        }
    p.m_west = w;
    p.m_south = s;
    // A little margin, so the east and north edges quantise inside the grid; but never past
    // a whole turn of longitude, which MapOpened cannot carry (PROTOCOL.md §3.12: (0, 360]).
    // A map that spans every longitude (the world, or one that crosses the antimeridian) gets
    // exactly 360 and its east edge is clamped into the last column by quantise().
    p.m_side_deg = std::min(360.0, std::max({e - w, n - s, 1e-6}) * (1 + 1e-9) + 1e-9);
    const int Z = options.zooms;
    p.m_extent_units = options.units_per_tile << (Z - 1);

    for (const auto& arc : map.arcs) {
        std::vector<GridPoint> q;
        q.reserve(arc.size());
        for (const auto& pt : arc) q.push_back(p.quantise(pt));
        p.m_arcs.push_back(std::move(q));
    }
    const std::size_t arcs = p.m_arcs.size();
    std::vector<std::vector<bool>> kept(arcs);
    for (std::size_t a = 0; a < arcs; ++a) kept[a].assign(p.m_arcs[a].size(), true);
    p.m_first_zoom.resize(arcs);
    for (std::size_t a = 0; a < arcs; ++a) {
        p.m_first_zoom[a].assign(p.m_arcs[a].size(), static_cast<std::uint8_t>(Z - 1));
    }

    // What the data itself has (overlapping arcs, rings folded onto themselves) is not the
    // simplification's doing: only crossings beyond these, per pair of arcs, are undone.
    const auto inherent = crossing_lines(p.m_arcs, nullptr);
    // Coarser zooms from finer ones, so every zoom's vertices are a subset of the next's.
    for (int z = Z - 2; z >= 0; --z) {
        const double tolerance =
            double(options.units_per_tile << (Z - 1 - z)) / options.pixels_per_tile;
        std::vector<std::vector<bool>> next(arcs);
        std::vector<double> tol(arcs, tolerance);
        for (std::size_t a = 0; a < arcs; ++a) next[a] = simplify(p.m_arcs[a], kept[a], tolerance);
        // Undo what crosses: halve the tolerance of the arcs involved until nothing does.
        for (int round = 0; round < 64; ++round) {
            std::vector<std::vector<GridPoint>> lines(arcs);
            for (std::size_t a = 0; a < arcs; ++a) lines[a] = select(p.m_arcs[a], next[a]);
            std::set<std::uint32_t> involved;
            for (const auto& [pair, n] : crossing_lines(lines, nullptr)) {
                const auto it = inherent.find(pair);
                if (it != inherent.end() && n <= it->second) continue;
                involved.insert(pair.first);
                involved.insert(pair.second);
            }
            if (involved.empty()) break;
            for (std::uint32_t a : involved) {
                tol[a] /= 2;
                next[a] = tol[a] < 0.5 ? kept[a] : simplify(p.m_arcs[a], kept[a], tol[a]);
            }
        }
        for (std::size_t a = 0; a < arcs; ++a) {
            for (std::size_t v = 0; v < next[a].size(); ++v) {
                if (next[a][v]) p.m_first_zoom[a][v] = static_cast<std::uint8_t>(z);
            }
        }
        kept = std::move(next);
    }

    for (std::uint32_t a = 0; a < arcs; ++a) {
        for (std::uint32_t v = 0; v < p.m_arcs[a].size(); ++v) {
            const TileKey key = p.tile_of(p.m_arcs[a][v], p.m_first_zoom[a][v]);
            auto& runs = p.m_tiles[key];
            if (runs.empty() || runs.back().arc != a) runs.push_back({a, {}});
            runs.back().vertices.push_back(v);
        }
    }
    return p;
}

std::vector<GridPoint> TilePyramid::arc_at_zoom(std::uint32_t arc, int zoom) const {
    std::vector<GridPoint> out;
    for (std::size_t v = 0; v < m_arcs.at(arc).size(); ++v) {
        if (m_first_zoom[arc][v] <= zoom) out.push_back(m_arcs[arc][v]);
    }
    return out;
}

GridPoint TilePyramid::quantise(const LonLat& q) const {
    const double u = double(m_extent_units) / m_side_deg;
    auto clampi = [&](double v) {
        return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(v)), 0,
                                        m_extent_units - 1);
    };
    return {clampi((q.lon - m_west) * u), clampi((q.lat - m_south) * u)};
}

LonLat TilePyramid::to_lon_lat(const GridPoint& g) const {
    // The centre of the grid cell, so quantising again gives the same cell.
    const double d = m_side_deg / double(m_extent_units);
    return {m_west + (double(g.x) + 0.5) * d, m_south + (double(g.y) + 0.5) * d};
}

TileKey TilePyramid::tile_of(const GridPoint& g, int zoom) const {
    const std::int64_t side = m_options.units_per_tile << (m_options.zooms - 1 - zoom);
    return {zoom, g.x / side, g.y / side};
}

LevelGrid<2> TilePyramid::level_grid() const {
    LevelGrid<2> grid;
    for (int z = 0; z < m_options.zooms; ++z) {
        grid.counts.push_back({std::int64_t{1} << z, std::int64_t{1} << z});
        grid.block_side.push_back(double(std::int64_t{1} << (m_options.zooms - 1 - z)));
    }
    return grid;
}

FoveaPoint<2> TilePyramid::fovea_point(const LonLat& q) const {
    const double tiles = double(std::int64_t{1} << (m_options.zooms - 1));
    return {(q.lon - m_west) / m_side_deg * tiles, (q.lat - m_south) / m_side_deg * tiles};
}

std::size_t TilePyramid::crossings_at_zoom(int zoom) const {
    std::vector<std::vector<GridPoint>> lines;
    for (std::uint32_t a = 0; a < m_arcs.size(); ++a) lines.push_back(arc_at_zoom(a, zoom));
    return count_crossings(lines);
}

}  // namespace fovea::common::geo
