#include "client/map/map_view.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "common/util/errors.hpp"

namespace fovea::client::map {

using namespace fovea::common;

namespace {
std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::size_t start = 0;
    while (start <= s.size()) {
        const auto at = s.find(sep, start);
        const std::string part =
            s.substr(start, at == std::string::npos ? std::string::npos : at - start);
        if (!part.empty()) out.push_back(part);
        if (at == std::string::npos) break;
        start = at + 1;
    }
    return out;
}
}  // namespace

FeatureFilter FeatureFilter::parse(const std::string& layers, const std::string& where) {
    FeatureFilter f;
    f.layers = split(layers, ',');
    for (const auto& item : split(where, ',')) {
        Condition c;
        std::size_t at = std::string::npos, len = 0;
        if ((at = item.find("^=")) != std::string::npos) {
            c.op = Condition::prefix;
            len = 2;
        } else if ((at = item.find("!=")) != std::string::npos) {
            c.op = Condition::not_equals;
            len = 2;
        } else if ((at = item.find('=')) != std::string::npos) {
            c.op = Condition::equals;
            len = 1;
        }
        if (at == std::string::npos || at == 0) {
            throw UsageError("--where '" + item +
                             "': expected KEY=VALUE, KEY^=PREFIX or KEY!=VALUE");
        }
        c.key = item.substr(0, at);
        c.value = item.substr(at + len);
        f.conditions.push_back(c);
    }
    return f;
}

bool FeatureFilter::keeps(const geo::Feature& f) const {
    if (!layers.empty() && std::find(layers.begin(), layers.end(), f.layer) == layers.end()) {
        return false;
    }
    for (const auto& c : conditions) {
        std::string value;
        if (c.key == "id") {
            value = f.id;
        } else if (const auto it = f.properties.find(c.key); it != f.properties.end()) {
            value = it->second;
        } else if (c.op != Condition::not_equals) {
            return false;
        }
        const bool ok = c.op == Condition::equals   ? value == c.value
                        : c.op == Condition::prefix ? value.rfind(c.value, 0) == 0
                                                    : value != c.value;
        if (!ok) return false;
    }
    return true;
}

PlanarMap fisheye_view(const geo::MapData& map, const FeatureFilter& filter, const Fisheye& fisheye,
                       double max_segment_px, ViewFigures* figures) {
    PlanarMap out;
    ViewFigures fig;
    // Each arc once, in first-use order; a clipped arc may give several pieces.
    std::map<std::uint32_t, std::vector<std::uint32_t>> pieces;
    std::map<std::uint32_t, bool> whole;  // the arc lies wholly inside the circle
    auto add_arc = [&](std::uint32_t arc, const std::string& layer) {
        if (pieces.count(arc)) return;
        const auto& points = map.arcs.at(arc);
        std::vector<std::uint32_t> ids;
        bool inside = points.size() >= 2;
        for (const auto& p : points) inside = inside && fisheye.inside(p);
        if (points.size() >= 2) {
            for (auto& piece : fisheye.map_polyline(points, max_segment_px)) {
                if (piece.size() < 2) continue;
                ids.push_back(static_cast<std::uint32_t>(out.lines.size()));
                fig.vertices += piece.size();
                out.lines.push_back(std::move(piece));
                out.line_layers.push_back(layer);
            }
        }
        whole[arc] = inside && ids.size() == 1;
        pieces[arc] = std::move(ids);
    };
    for (const auto& f : map.features) {
        if (!filter.keeps(f)) continue;
        ++fig.features;
        for (const auto& polygon : f.polygons)
            for (const auto& ring : polygon.rings)
                for (const auto& r : ring.arcs) add_arc(r.arc, f.layer);
        for (const auto& line : f.lines)
            for (const auto& r : line) add_arc(r.arc, f.layer);
    }
    // Regions: the rings whose arcs are all whole, so their areas are defined and constrained.
    std::set<std::vector<std::pair<std::uint32_t, bool>>> seen_rings;
    for (std::size_t fi = 0; fi < map.features.size(); ++fi) {
        const geo::Feature& f = map.features[fi];
        if (!filter.keeps(f)) continue;
        for (const auto& polygon : f.polygons) {
            for (const auto& ring : polygon.rings) {
                Region region;
                region.name = f.properties.count("name") ? f.properties.at("name") : f.id;
                region.feature = static_cast<std::uint32_t>(fi);
                bool ok = !ring.arcs.empty();
                std::vector<std::pair<std::uint32_t, bool>> key;
                for (const auto& r : ring.arcs) {
                    if (!whole[r.arc]) {
                        ok = false;
                        break;
                    }
                    region.boundary.push_back({pieces[r.arc][0], r.reversed});
                    key.push_back({r.arc, r.reversed});
                }
                // The same ring in two layers (a state that is one county) counts once.
                if (ok && seen_rings.insert(key).second) out.regions.push_back(std::move(region));
            }
        }
    }
    fig.arcs = pieces.size();
    fig.regions = out.regions.size();
    if (figures) *figures = fig;
    return out;
}

}  // namespace fovea::client::map
