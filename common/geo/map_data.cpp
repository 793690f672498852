#include "common/geo/map_data.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "common/util/errors.hpp"

namespace fovea::common::geo {

namespace {

// ordered_json keeps the objects in file order, which is the order of MapData::layers.
using Json = nlohmann::ordered_json;

std::string number_text(double v) {
    // Shortest text that reads back as the same double: 6 prints as "6", 2.5 as "2.5".
    std::array<char, 64> buffer{};
    const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), v);
    return std::string(buffer.data(), result.ptr);
}

/// A JSON value as property text: strings as they are, numbers printed, null empty.
std::string value_text(const Json& v) {
    switch (v.type()) {
        case Json::value_t::string:
            return v.get<std::string>();
        case Json::value_t::number_integer:
            return std::to_string(v.get<std::int64_t>());
        case Json::value_t::number_unsigned:
            return std::to_string(v.get<std::uint64_t>());
        case Json::value_t::number_float:
            return number_text(v.get<double>());
        case Json::value_t::boolean:
            return v.get<bool>() ? "true" : "false";
        case Json::value_t::null:
        case Json::value_t::discarded:
            return "";
        default:
            // Arrays and objects have no text form of their own: keep them as JSON.
            return v.dump();
    }
}

std::string point_text(const LonLat& p) {
    return "(lon " + number_text(p.lon) + ", lat " + number_text(p.lat) + ")";
}

bool in_range(const LonLat& p) {
    // Written so that NaN is out of range too.
    return p.lon >= -180 && p.lon <= 180 && p.lat >= -90 && p.lat <= 90;
}

std::string range_problem(const LonLat& p, std::size_t index) {
    return "point " + std::to_string(index) + " " + point_text(p) +
           " is outside lon [-180, 180] / lat [-90, 90]";
}

Json parse_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(path.string() + ": cannot open the file");
    try {
        return Json::parse(in);
    } catch (const Json::exception& e) {
        throw FormatError(path.string() + ": broken JSON: " + e.what());
    }
}

std::string type_of(const Json& j) {
    if (!j.is_object()) return "";
    const auto it = j.find("type");
    if (it == j.end() || !it->is_string()) return "";
    return it->get<std::string>();
}

/// The description of a feature that errors start with: "file: object 'x' feature 3 (id 09)".
std::string feature_where(const std::string& prefix, std::size_t index, const Json& geometry) {
    std::string where = prefix + " feature " + std::to_string(index);
    if (geometry.is_object()) {
        const auto id = geometry.find("id");
        if (id != geometry.end() && !id->is_null()) where += " (id " + value_text(*id) + ")";
    }
    return where;
}

void read_id_and_properties(const Json& source, Feature& feature, const std::string& where) {
    if (!source.is_object()) return;
    if (const auto id = source.find("id"); id != source.end()) feature.id = value_text(*id);
    const auto props = source.find("properties");
    if (props == source.end() || props->is_null()) return;
    if (!props->is_object()) throw FormatError(where + ": 'properties' is not an object");
    for (const auto& [key, value] : props->items()) feature.properties[key] = value_text(value);
}

bool no_geometry_type(const std::string& type) { return type == "Point" || type == "MultiPoint"; }

// ---------------------------------------------------------------------------------------
// TopoJSON (https://github.com/topojson/topojson-specification)

class TopoReader {
  public:
    explicit TopoReader(const std::filesystem::path& path) : m_file(path.string()) {}

    MapData read(const Json& root) {
        if (!root.is_object()) throw FormatError(m_file + ": the top level is not an object");
        read_transform(root);
        const auto arcs = root.find("arcs");
        if (arcs == root.end()) throw FormatError(m_file + ": missing \"arcs\"");
        read_arcs(*arcs);
        const auto objects = root.find("objects");
        if (objects == root.end()) throw FormatError(m_file + ": missing \"objects\"");
        if (!objects->is_object()) throw FormatError(m_file + ": \"objects\" is not an object");
        for (const auto& [name, object] : objects->items()) read_object(name, object);
        // An arc that no feature uses is still part of the file: its problems are errors too.
        for (std::size_t i = 0; i < m_arc_problems.size(); ++i) {
            if (!m_arc_problems[i].empty())
                throw FormatError(m_file + ": arc " + std::to_string(i) + ": " + m_arc_problems[i]);
        }
        return std::move(m_data);
    }

  private:
    void read_transform(const Json& root) {
        const auto t = root.find("transform");
        if (t == root.end() || t->is_null()) return;
        const auto pair = [&](const char* field, std::array<double, 2>& out) {
            const auto it = t->find(field);
            if (it == t->end() || !it->is_array() || it->size() < 2 || !(*it)[0].is_number() ||
                !(*it)[1].is_number())
                throw FormatError(m_file + ": transform." + field + " is not [x, y]");
            out = {(*it)[0].get<double>(), (*it)[1].get<double>()};
        };
        if (!t->is_object()) throw FormatError(m_file + ": \"transform\" is not an object");
        pair("scale", m_scale);
        pair("translate", m_translate);
        m_quantised = true;
    }

    void read_arcs(const Json& arcs) {
        if (!arcs.is_array()) throw FormatError(m_file + ": \"arcs\" is not an array");
        m_data.arcs.reserve(arcs.size());
        m_arc_problems.assign(arcs.size(), std::string());
        for (std::size_t i = 0; i < arcs.size(); ++i) {
            const Json& arc = arcs[i];
            const std::string where = m_file + ": arc " + std::to_string(i);
            if (!arc.is_array()) throw FormatError(where + " is not an array of positions");
            std::vector<LonLat> points;
            points.reserve(arc.size());
            // Quantised arcs are delta-coded integers: sum them before scaling, so two arcs
            // that share a point decode it to the very same doubles.
            double qx = 0, qy = 0;
            for (std::size_t k = 0; k < arc.size(); ++k) {
                const Json& pos = arc[k];
                if (!pos.is_array() || pos.size() < 2 || !pos[0].is_number() || !pos[1].is_number())
                    throw FormatError(where + " position " + std::to_string(k) + " is not [x, y]");
                const double x = pos[0].get<double>(), y = pos[1].get<double>();
                LonLat p;
                if (m_quantised) {
                    qx += x;
                    qy += y;
                    p = {qx * m_scale[0] + m_translate[0], qy * m_scale[1] + m_translate[1]};
                } else {
                    p = {x, y};
                }
                if (!in_range(p) && m_arc_problems[i].empty())
                    m_arc_problems[i] = range_problem(p, k);
                points.push_back(p);
            }
            if (points.size() < 2) {
                m_arc_problems[i] =
                    "has " + std::to_string(points.size()) + " point(s); an arc needs at least 2";
            }
            m_data.arcs.push_back(std::move(points));
        }
    }

    void read_object(const std::string& name, const Json& object) {
        m_data.layers.push_back(name);
        const std::string prefix = m_file + ": object '" + name + "'";
        if (type_of(object) == "GeometryCollection") {
            const auto geometries = object.find("geometries");
            if (geometries == object.end() || !geometries->is_array())
                throw FormatError(prefix + ": 'geometries' is not an array");
            for (std::size_t k = 0; k < geometries->size(); ++k) {
                const Json& g = (*geometries)[k];
                add_feature(name, g, feature_where(prefix, k, g));
            }
        } else {
            add_feature(name, object, prefix);
        }
    }

    void add_feature(const std::string& layer, const Json& geometry, const std::string& where) {
        if (!geometry.is_object()) throw FormatError(where + ": the geometry is not an object");
        Feature feature;
        feature.layer = layer;
        read_id_and_properties(geometry, feature, where);
        read_geometry(geometry, feature, where);
        m_data.features.push_back(std::move(feature));
    }

    void read_geometry(const Json& g, Feature& feature, const std::string& where) {
        const auto type_it = g.find("type");
        if (type_it == g.end()) throw FormatError(where + ": the geometry has no \"type\"");
        if (type_it->is_null()) return;  // TopoJSON's null geometry: a feature without shape
        if (!type_it->is_string()) throw FormatError(where + ": \"type\" is not a string");
        const std::string type = type_it->get<std::string>();
        if (no_geometry_type(type)) return;
        if (type == "GeometryCollection") {
            // Nested collections merge into one feature: the outer level names the feature.
            const auto members = g.find("geometries");
            if (members == g.end() || !members->is_array())
                throw FormatError(where + ": 'geometries' is not an array");
            for (const Json& m : *members) {
                if (!m.is_object()) throw FormatError(where + ": a member is not an object");
                read_geometry(m, feature, where);
            }
            return;
        }
        const bool known = type == "Polygon" || type == "MultiPolygon" || type == "LineString" ||
                           type == "MultiLineString";
        if (!known) throw FormatError(where + ": unknown geometry type '" + type + "'");
        const auto arcs_it = g.find("arcs");
        if (arcs_it == g.end() || !arcs_it->is_array())
            throw FormatError(where + ": " + type + " has no \"arcs\" array");
        const Json& arcs = *arcs_it;
        if (type == "Polygon") {
            feature.polygons.push_back(polygon(arcs, feature.polygons.size(), where));
        } else if (type == "MultiPolygon") {
            for (const Json& p : arcs)
                feature.polygons.push_back(polygon(p, feature.polygons.size(), where));
        } else if (type == "LineString") {
            feature.lines.push_back(line(arcs, feature.lines.size(), where));
        } else {
            for (const Json& l : arcs)
                feature.lines.push_back(line(l, feature.lines.size(), where));
        }
    }

    Polygon polygon(const Json& rings, std::size_t index, const std::string& where) {
        const std::string name = "polygon " + std::to_string(index);
        if (!rings.is_array()) throw FormatError(where + ": " + name + " is not an array of rings");
        Polygon polygon;
        for (std::size_t r = 0; r < rings.size(); ++r) {
            const std::string ring_name = "ring " + std::to_string(r) + " of " + name;
            Ring ring{arc_list(rings[r], ring_name, where)};
            if (ring.arcs.empty()) throw FormatError(where + ": " + ring_name + " has no arcs");
            const LonLat start = first_point(ring.arcs.front());
            const LonLat end = last_point(ring.arcs.back());
            if (!(start == end)) {
                if (!one_step_apart(start, end))
                    throw FormatError(where + ": " + ring_name + " is not closed: it starts at " +
                                      point_text(start) + " but ends at " + point_text(end));
                close_ring(ring, end, start, where + ": " + ring_name);
            }
            polygon.rings.push_back(std::move(ring));
        }
        return polygon;
    }

    std::vector<ArcRef> line(const Json& refs, std::size_t index, const std::string& where) {
        const std::string name = "line " + std::to_string(index);
        auto arcs = arc_list(refs, name, where);
        if (arcs.empty()) throw FormatError(where + ": " + name + " has no arcs");
        return arcs;
    }

    /// The arc references of one ring or line, checked: in range, sound arcs, chained.
    std::vector<ArcRef> arc_list(const Json& refs, const std::string& name,
                                 const std::string& where) {
        if (!refs.is_array()) throw FormatError(where + ": " + name + " is not an array of arcs");
        std::vector<ArcRef> out;
        out.reserve(refs.size());
        const auto count = static_cast<std::int64_t>(m_data.arcs.size());
        for (const Json& v : refs) {
            if (!v.is_number_integer())
                throw FormatError(where + ": " + name + ": arc index " + value_text(v) +
                                  " is not an integer");
            const std::int64_t raw = v.get<std::int64_t>();
            // TopoJSON writes a reversed arc i as ~i, that is −i − 1.
            const bool reversed = raw < 0;
            const std::int64_t index = reversed ? ~raw : raw;
            if (index >= count)
                throw FormatError(where + ": arc index " + std::to_string(raw) + " out of range (" +
                                  std::to_string(count) + " arcs)");
            const auto arc = static_cast<std::uint32_t>(index);
            if (!m_arc_problems[arc].empty())
                throw FormatError(where + ": arc " + std::to_string(arc) + ": " +
                                  m_arc_problems[arc]);
            const ArcRef ref{arc, reversed};
            if (!out.empty()) {
                const LonLat end = last_point(out.back());
                const LonLat start = first_point(ref);
                if (!(end == start))
                    throw FormatError(where + ": " + name + ": arcs do not chain: arc " +
                                      std::to_string(out.back().arc) + " ends at " +
                                      point_text(end) + " but arc " + std::to_string(arc) +
                                      " starts at " + point_text(start));
            }
            out.push_back(ref);
        }
        return out;
    }

    /// True when a and b differ by at most one quantisation step in each coordinate.
    bool one_step_apart(const LonLat& a, const LonLat& b) const {
        if (!m_quantised) return false;
        // Both decode from integers: the difference over the scale is an integer, up to
        // rounding.
        const double steps_x = std::abs(a.lon - b.lon) / std::abs(m_scale[0]);
        const double steps_y = std::abs(a.lat - b.lat) / std::abs(m_scale[1]);
        return steps_x < 1.5 && steps_y < 1.5;
    }

    /// Closes a ring whose end `from` is one quantisation step short of its start `to`.
    void close_ring(Ring& ring, const LonLat& from, const LonLat& to, const std::string& where) {
        // us-atlas 3.0.1 has such rings (Illinois in counties-10m.json, and a nation ring
        // there): quantising and simplifying dropped from the ring the one-step arc that
        // closed it, but kept the arc in the file. Close the gap with that arc when one joins
        // the two points, so the border stays shared with the neighbour that uses it.
        std::optional<ArcRef> link;
        for (std::size_t i = 0; i < m_data.arcs.size() && !link; ++i) {
            const auto& a = m_data.arcs[i];
            if (a.size() != 2 || !m_arc_problems[i].empty()) continue;
            if (a.front() == from && a.back() == to) link = ArcRef{std::uint32_t(i), false};
            if (a.front() == to && a.back() == from) link = ArcRef{std::uint32_t(i), true};
        }
        std::string how;
        if (link) {
            how = "with arc " + std::to_string(link->arc) + (link->reversed ? " reversed" : "");
        } else {
            m_data.arcs.push_back({from, to});
            m_arc_problems.emplace_back();
            link = ArcRef{std::uint32_t(m_data.arcs.size() - 1), false};
            how = "with a new arc " + std::to_string(link->arc);
        }
        ring.arcs.push_back(*link);
        m_data.warnings.push_back(where + " was one quantisation step short of closed " +
                                  point_text(from) + " -> " + point_text(to) + "; closed " + how);
    }

    // Only for arcs already checked sound (at least 2 points).
    LonLat first_point(const ArcRef& r) const {
        const auto& a = m_data.arcs[r.arc];
        return r.reversed ? a.back() : a.front();
    }
    LonLat last_point(const ArcRef& r) const {
        const auto& a = m_data.arcs[r.arc];
        return r.reversed ? a.front() : a.back();
    }

    std::string m_file;
    MapData m_data;
    std::vector<std::string> m_arc_problems;  ///< per arc, empty when the arc is sound
    bool m_quantised = false;
    std::array<double, 2> m_scale{1, 1};
    std::array<double, 2> m_translate{0, 0};
};

// ---------------------------------------------------------------------------------------
// GeoJSON (RFC 7946)

class GeoReader {
  public:
    explicit GeoReader(const std::filesystem::path& path)
        : m_file(path.string()), m_layer(path.stem().string()) {}

    MapData read(const Json& root) {
        m_data.layers.push_back(m_layer);
        const std::string type = type_of(root);
        if (type == "FeatureCollection") {
            const auto features = root.find("features");
            if (features == root.end() || !features->is_array())
                throw FormatError(m_file + ": \"features\" is not an array");
            for (std::size_t k = 0; k < features->size(); ++k) {
                const Json& f = (*features)[k];
                read_feature(f, feature_where(m_file + ":", k, f));
            }
        } else if (type == "Feature") {
            read_feature(root, feature_where(m_file + ":", 0, root));
        } else if (!type.empty()) {
            Feature feature;
            feature.layer = m_layer;
            read_geometry(root, feature, m_file + ": the geometry");
            m_data.features.push_back(std::move(feature));
        } else {
            throw FormatError(m_file + ": not GeoJSON: the top level has no \"type\" string");
        }
        return std::move(m_data);
    }

  private:
    void read_feature(const Json& f, const std::string& where) {
        if (type_of(f) != "Feature") throw FormatError(where + ": \"type\" is not \"Feature\"");
        Feature feature;
        feature.layer = m_layer;
        read_id_and_properties(f, feature, where);
        const auto geometry = f.find("geometry");
        if (geometry == f.end()) throw FormatError(where + ": missing \"geometry\"");
        if (!geometry->is_null()) read_geometry(*geometry, feature, where);
        m_data.features.push_back(std::move(feature));
    }

    void read_geometry(const Json& g, Feature& feature, const std::string& where) {
        if (!g.is_object()) throw FormatError(where + ": the geometry is not an object");
        const std::string type = type_of(g);
        if (type.empty()) throw FormatError(where + ": the geometry has no \"type\" string");
        if (no_geometry_type(type)) return;
        if (type == "GeometryCollection") {
            const auto members = g.find("geometries");
            if (members == g.end() || !members->is_array())
                throw FormatError(where + ": 'geometries' is not an array");
            for (const Json& m : *members) read_geometry(m, feature, where);
            return;
        }
        const bool known = type == "Polygon" || type == "MultiPolygon" || type == "LineString" ||
                           type == "MultiLineString";
        if (!known) throw FormatError(where + ": unknown geometry type '" + type + "'");
        const auto coords_it = g.find("coordinates");
        if (coords_it == g.end() || !coords_it->is_array())
            throw FormatError(where + ": " + type + " has no \"coordinates\" array");
        const Json& c = *coords_it;
        if (type == "Polygon") {
            feature.polygons.push_back(polygon(c, feature.polygons.size(), where));
        } else if (type == "MultiPolygon") {
            for (const Json& p : c)
                feature.polygons.push_back(polygon(p, feature.polygons.size(), where));
        } else if (type == "LineString") {
            feature.lines.push_back(
                {line(c, "line " + std::to_string(feature.lines.size()), 2, false, where)});
        } else {
            for (const Json& l : c)
                feature.lines.push_back(
                    {line(l, "line " + std::to_string(feature.lines.size()), 2, false, where)});
        }
    }

    Polygon polygon(const Json& rings, std::size_t index, const std::string& where) {
        const std::string name = "polygon " + std::to_string(index);
        if (!rings.is_array()) throw FormatError(where + ": " + name + " is not an array of rings");
        Polygon polygon;
        for (std::size_t r = 0; r < rings.size(); ++r) {
            const std::string ring_name = "ring " + std::to_string(r) + " of " + name;
            polygon.rings.push_back(Ring{{line(rings[r], ring_name, 4, true, where)}});
        }
        return polygon;
    }

    /// Reads one ring or line of positions into a new arc and refers to it.
    ArcRef line(const Json& positions, const std::string& name, std::size_t min_positions,
                bool closed, const std::string& where) {
        if (!positions.is_array())
            throw FormatError(where + ": " + name + " is not an array of positions");
        std::vector<LonLat> points;
        points.reserve(positions.size());
        for (std::size_t k = 0; k < positions.size(); ++k) {
            const Json& pos = positions[k];
            if (!pos.is_array() || pos.size() < 2 || !pos[0].is_number() || !pos[1].is_number())
                throw FormatError(where + ": " + name + ": position " + std::to_string(k) +
                                  " is not [lon, lat]");
            const LonLat p{pos[0].get<double>(), pos[1].get<double>()};
            if (!in_range(p)) throw FormatError(where + ": " + name + ": " + range_problem(p, k));
            points.push_back(p);
        }
        if (points.size() < min_positions)
            throw FormatError(where + ": " + name + " has " + std::to_string(points.size()) +
                              " position(s); it needs at least " + std::to_string(min_positions));
        if (closed && !(points.front() == points.back()))
            throw FormatError(where + ": " + name + " is not closed: it starts at " +
                              point_text(points.front()) + " but ends at " +
                              point_text(points.back()));
        m_data.arcs.push_back(std::move(points));
        return ArcRef{static_cast<std::uint32_t>(m_data.arcs.size() - 1), false};
    }

    std::string m_file;
    std::string m_layer;
    MapData m_data;
};

// ---------------------------------------------------------------------------------------
// Sniffing: the top-level "type", found by a SAX pass that stops as soon as it is seen.

class TypeSniffer : public nlohmann::json_sax<Json> {
  public:
    std::string type;

    bool null() override { return value(); }
    bool boolean(bool) override { return value(); }
    bool number_integer(number_integer_t) override { return value(); }
    bool number_unsigned(number_unsigned_t) override { return value(); }
    bool number_float(number_float_t, const string_t&) override { return value(); }
    bool string(string_t& s) override {
        if (m_depth == 1 && m_type_next) {
            type = s;
            return false;
        }
        return true;
    }
    bool binary(binary_t&) override { return value(); }
    bool start_object(std::size_t) override {
        if (!value()) return false;
        ++m_depth;
        return true;
    }
    bool key(string_t& k) override {
        if (m_depth == 1) m_type_next = k == "type";
        return true;
    }
    bool end_object() override {
        --m_depth;
        return m_depth > 0;
    }
    bool start_array(std::size_t) override {
        // A map's top level is an object; an array there is not a map.
        if (m_depth == 0 || !value()) return false;
        ++m_depth;
        return true;
    }
    bool end_array() override {
        --m_depth;
        return true;
    }
    bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
        return false;
    }

  private:
    /// A value other than a string: stop when it is the top-level "type".
    bool value() const { return !(m_depth == 1 && m_type_next); }

    int m_depth = 0;
    bool m_type_next = false;
};

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

}  // namespace

std::vector<LonLat> MapData::points(const ArcRef& r) const {
    FOVEA_CHECK(r.arc < arcs.size());
    std::vector<LonLat> out = arcs[r.arc];
    if (r.reversed) std::reverse(out.begin(), out.end());
    return out;
}

std::vector<LonLat> MapData::ring_points(const Ring& ring) const {
    std::vector<LonLat> out;
    for (const ArcRef& r : ring.arcs) {
        const std::vector<LonLat> pts = points(r);
        // Each arc starts where the one before it ends: keep that point once.
        const auto first = out.empty() ? pts.begin() : pts.begin() + 1;
        out.insert(out.end(), first, pts.end());
    }
    return out;
}

MapData read_topojson(const std::filesystem::path& path) {
    const Json root = parse_file(path);
    return TopoReader(path).read(root);
}

MapData read_geojson(const std::filesystem::path& path) {
    const Json root = parse_file(path);
    return GeoReader(path).read(root);
}

MapData read_map(const std::filesystem::path& path) {
    const Json root = parse_file(path);
    if (type_of(root) == "Topology") return TopoReader(path).read(root);
    return GeoReader(path).read(root);
}

bool looks_like_map(const std::filesystem::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext != ".json" && ext != ".geojson" && ext != ".topojson") return false;
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    TypeSniffer sniffer;
    Json::sax_parse(in, &sniffer);
    static constexpr std::string_view map_types[] = {
        "Topology",   "FeatureCollection", "Feature", "Point",        "MultiPoint",
        "LineString", "MultiLineString",   "Polygon", "MultiPolygon", "GeometryCollection"};
    return std::find(std::begin(map_types), std::end(map_types), sniffer.type) !=
           std::end(map_types);
}

}  // namespace fovea::common::geo
