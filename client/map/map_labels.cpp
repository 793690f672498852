#include "client/map/map_labels.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

#include "common/util/errors.hpp"

namespace fovea::client::map {

namespace {

// The boundary walk of a region as one closed ring of points.
std::vector<Point2> ring(const PlanarMap& map, const Region& region) {
    std::vector<Point2> out;
    for (const LineRef& ref : region.boundary) {
        FOVEA_CHECK(ref.line < map.lines.size());
        const Polyline& l = map.lines[ref.line];
        if (ref.reversed) {
            out.insert(out.end(), l.rbegin(), l.rend());
        } else {
            out.insert(out.end(), l.begin(), l.end());
        }
    }
    return out;
}

}  // namespace

std::vector<Point2> interior_points(const PlanarMap& map, const Region& region) {
    const std::vector<Point2> r = ring(map, region);
    if (r.size() < 3) return {};
    double y_min = r[0].y, y_max = r[0].y;
    for (const Point2& p : r) {
        y_min = std::min(y_min, p.y);
        y_max = std::max(y_max, p.y);
    }
    if (!(y_max > y_min)) return {};
    // On each of 31 scan lines (thirty-seconds of the height) the middle of its widest inside
    // span, widest first: a convex region's first point is at its middle, a crooked one's
    // where it is widest, and the others are places to fall back on.
    std::vector<std::pair<double, Point2>> found;
    for (int k = 1; k < 32; ++k) {
        const double y = y_min + (y_max - y_min) * k / 32.0;
        std::vector<double> xs;
        for (std::size_t i = 0; i < r.size(); ++i) {
            const Point2& a = r[i];
            const Point2& b = r[(i + 1) % r.size()];  // the walk closes with a straight segment
            // Half-open in y, so a vertex on the scan line is counted once.
            if ((a.y > y) != (b.y > y)) xs.push_back(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
        }
        std::sort(xs.begin(), xs.end());
        double best_width = 0;
        Point2 best;
        for (std::size_t i = 0; i + 1 < xs.size(); i += 2) {
            const double w = xs[i + 1] - xs[i];
            if (w > best_width) {
                best_width = w;
                best = Point2{0.5 * (xs[i] + xs[i + 1]), y};
            }
        }
        // Prefer the middle height among equally wide spans: weigh by closeness to it.
        if (best_width > 0) found.push_back({best_width * (1 - std::abs(k - 16) / 64.0), best});
    }
    std::stable_sort(found.begin(), found.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<Point2> out;
    for (const auto& [w, p] : found) out.push_back(p);
    return out;
}

std::optional<Point2> interior_point(const PlanarMap& map, const Region& region) {
    const auto points = interior_points(map, region);
    if (points.empty()) return std::nullopt;
    return points.front();
}

std::vector<MapLabel> place_labels(const PlanarMap& map, const std::vector<std::string>& texts,
                                   const MeasureText& measure, int size_px,
                                   const std::vector<LabelBox>& reserved, double margin_px) {
    FOVEA_CHECK(texts.size() == map.regions.size());
    // The largest ring of each (feature, text): a state of many islands is named once.
    std::map<std::pair<std::uint32_t, std::string>, std::pair<double, std::size_t>> largest;
    for (std::size_t i = 0; i < map.regions.size(); ++i) {
        if (texts[i].empty()) continue;
        const double area = std::abs(region_area(map, map.regions[i]));
        auto [it, fresh] = largest.try_emplace({map.regions[i].feature, texts[i]}, area, i);
        if (!fresh && area > it->second.first) it->second = {area, i};
    }
    std::vector<std::pair<double, std::size_t>> order;
    for (const auto& [key, entry] : largest) order.push_back(entry);
    // Largest first; equal areas by region index, so the result never depends on map order.
    std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
        return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    std::vector<MapLabel> placed;
    for (const auto& [area, i] : order) {
        const auto [w, h] = measure(texts[i]);
        // The best interior point whose box is free.
        for (const Point2& anchor : interior_points(map, map.regions[i])) {
            const LabelBox box{anchor.x - 0.5 * w - margin_px, anchor.y - 0.5 * h - margin_px,
                               anchor.x + 0.5 * w + margin_px, anchor.y + 0.5 * h + margin_px};
            if (box.x0 < 0 || box.y0 < 0 || box.x1 > size_px || box.y1 > size_px) continue;
            if (std::any_of(reserved.begin(), reserved.end(),
                            [&](const LabelBox& r) { return r.overlaps(box); }))
                continue;
            if (std::any_of(placed.begin(), placed.end(),
                            [&](const MapLabel& l) { return l.box.overlaps(box); }))
                continue;
            placed.push_back({texts[i], anchor, box, i});
            break;
        }
    }
    return placed;
}

std::array<double, 3> palette_color(std::size_t index) {
    // ColorBrewer's "Set3" (12 pale qualitative colours): dark lines and black text stay
    // readable over every one, and neighbours in the list differ in hue.
    static constexpr std::array<std::array<int, 3>, 12> set3{{{141, 211, 199},
                                                              {255, 255, 179},
                                                              {190, 186, 218},
                                                              {251, 128, 114},
                                                              {128, 177, 211},
                                                              {253, 180, 98},
                                                              {179, 222, 105},
                                                              {252, 205, 229},
                                                              {217, 217, 217},
                                                              {188, 128, 189},
                                                              {204, 235, 197},
                                                              {255, 237, 111}}};
    const auto& c = set3[index % set3.size()];
    return {c[0] / 255.0, c[1] / 255.0, c[2] / 255.0};
}

std::vector<std::optional<std::array<double, 3>>> fills_by_value(
    const PlanarMap& map, const std::vector<std::optional<std::string>>& values) {
    FOVEA_CHECK(values.size() == map.regions.size());
    std::map<std::string, std::size_t> rank;  // sorted distinct values → 0, 1, …
    for (const auto& v : values)
        if (v) rank.emplace(*v, 0);
    std::size_t next = 0;
    for (auto& [value, r] : rank) r = next++;
    // Values that border each other: their regions share a line.
    std::vector<std::vector<std::size_t>> users(map.lines.size());
    for (std::size_t i = 0; i < map.regions.size(); ++i) {
        if (!values[i]) continue;
        for (const LineRef& ref : map.regions[i].boundary) {
            FOVEA_CHECK(ref.line < map.lines.size());
            users[ref.line].push_back(rank.at(*values[i]));
        }
    }
    std::vector<std::set<std::size_t>> borders(rank.size());
    for (const auto& u : users)
        for (const std::size_t a : u)
            for (const std::size_t b : u)
                if (a != b) borders[a].insert(b);
    constexpr std::size_t palette_size = 12;
    std::vector<std::size_t> colour(rank.size(), 0), used(palette_size, 0);
    for (std::size_t v = 0; v < rank.size(); ++v) {
        std::array<bool, palette_size> taken{};
        for (const std::size_t n : borders[v])
            if (n < v) taken[colour[n]] = true;
        std::size_t best = palette_size;
        for (std::size_t k = 0; k < palette_size; ++k)
            if (!taken[k] && (best == palette_size || used[k] < used[best])) best = k;
        // Twelve bordering values take every colour: the least used one, a neighbour's too.
        if (best == palette_size)
            best = std::size_t(std::min_element(used.begin(), used.end()) - used.begin());
        colour[v] = best;
        ++used[best];
    }
    std::vector<std::optional<std::array<double, 3>>> out(values.size());
    for (std::size_t i = 0; i < values.size(); ++i)
        if (values[i]) out[i] = palette_color(colour[rank.at(*values[i])]);
    return out;
}

std::vector<ScaleTick> fisheye_scale(const Fisheye& fisheye, double bar_px,
                                     const std::vector<double>& radii_px) {
    std::vector<ScaleTick> out;
    for (const double r : radii_px) {
        FOVEA_CHECK(r >= 0 && bar_px > 0);
        out.push_back(
            {r, (fisheye.ground_m_at_radius(r + bar_px) - fisheye.ground_m_at_radius(r)) / 1000});
    }
    return out;
}

}  // namespace fovea::client::map
