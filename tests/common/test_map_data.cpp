// Reading maps: us-atlas TopoJSON as it is published, small TopoJSON and GeoJSON files, and
// the refusals of broken ones (DESIGN.md §5, issue 5).

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "common/geo/map_data.hpp"
#include "common/util/errors.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common::geo {
namespace {

std::filesystem::path write_file(const test::TempDir& dir, const std::string& name,
                                 const std::string& text) {
    const auto path = dir / name;
    std::ofstream(path) << text;
    return path;
}

/// The message of the FormatError that reading `path` throws, or "no error".
std::string format_error(const std::filesystem::path& path) {
    try {
        read_map(path);
    } catch (const FormatError& e) {
        return e.what();
    }
    return "no error";
}

std::vector<const Feature*> layer(const MapData& m, const std::string& name) {
    std::vector<const Feature*> out;
    for (const Feature& f : m.features)
        if (f.layer == name) out.push_back(&f);
    return out;
}

const Feature& feature_with_id(const MapData& m, const std::string& layer_name,
                               const std::string& id) {
    for (const Feature& f : m.features)
        if (f.layer == layer_name && f.id == id) return f;
    throw std::runtime_error("no feature " + id + " in " + layer_name);
}

/// For every arc: the (feature id, reversed) of each ring reference to it in `layer_name`.
std::map<std::uint32_t, std::vector<std::pair<std::string, bool>>> arc_users(
    const MapData& m, const std::string& layer_name) {
    std::map<std::uint32_t, std::vector<std::pair<std::string, bool>>> users;
    for (const Feature* f : layer(m, layer_name))
        for (const Polygon& p : f->polygons)
            for (const Ring& r : p.rings)
                for (const ArcRef& a : r.arcs) users[a.arc].push_back({f->id, a.reversed});
    return users;
}

// ---- us-atlas 3.0.1 ------------------------------------------------------------------------

TEST(MapData, UsAtlasCountiesHaveThePublishedCounts) {
    const MapData m = read_topojson(test::require_dataset("counties-10m.json"));
    EXPECT_EQ(m.features.size(), 3231u + 56u + 1u);
    EXPECT_EQ(m.layers, (std::vector<std::string>{"counties", "states", "nation"}));
    EXPECT_EQ(layer(m, "counties").size(), 3231u);
    EXPECT_EQ(layer(m, "states").size(), 56u);
    EXPECT_EQ(layer(m, "nation").size(), 1u);
    EXPECT_EQ(m.arcs.size(), 9869u);
    std::size_t points = 0;
    for (const auto& a : m.arcs) points += a.size();
    EXPECT_EQ(points, 46565u);
}

TEST(MapData, UsAtlasConnecticutIsState09WithItsEightCounties) {
    const MapData m = read_topojson(test::require_dataset("counties-10m.json"));
    EXPECT_EQ(feature_with_id(m, "states", "09").properties.at("name"), "Connecticut");
    std::set<std::string> names;
    for (const Feature* f : layer(m, "counties"))
        if (f->id.rfind("09", 0) == 0) names.insert(f->properties.at("name"));
    EXPECT_EQ(names, (std::set<std::string>{"Fairfield", "Hartford", "Litchfield", "Middlesex",
                                            "New Haven", "New London", "Tolland", "Windham"}));
    EXPECT_EQ(feature_with_id(m, "counties", "09003").properties.at("name"), "Hartford");
}

TEST(MapData, UsAtlasDecodesToTrueLonLatAndClosedRings) {
    const MapData m = read_topojson(test::require_dataset("counties-10m.json"));
    // The city of Hartford (72.68° W, 41.76° N) lies inside its county's bounding box.
    const Feature& hartford = feature_with_id(m, "counties", "09003");
    ASSERT_EQ(hartford.polygons.size(), 1u);
    const auto ring = m.ring_points(hartford.polygons[0].rings[0]);
    double lo_lon = 180, hi_lon = -180, lo_lat = 90, hi_lat = -90;
    for (const LonLat& p : ring) {
        lo_lon = std::min(lo_lon, p.lon), hi_lon = std::max(hi_lon, p.lon);
        lo_lat = std::min(lo_lat, p.lat), hi_lat = std::max(hi_lat, p.lat);
    }
    EXPECT_LT(lo_lon, -72.68);
    EXPECT_GT(hi_lon, -72.68);
    EXPECT_LT(lo_lat, 41.76);
    EXPECT_GT(hi_lat, 41.76);
    EXPECT_LT(hi_lon - lo_lon, 1.0);
    // Every ring of every feature closes on itself, exactly.
    for (const Feature& f : m.features)
        for (const Polygon& p : f.polygons)
            for (const Ring& r : p.rings) {
                const auto pts = m.ring_points(r);
                ASSERT_GE(pts.size(), 2u) << f.id;
                EXPECT_EQ(pts.front(), pts.back()) << f.layer << " " << f.id;
            }
}

TEST(MapData, UsAtlasCountyBorderIsOneArcSharedByBothNeighbours) {
    const MapData m = read_topojson(test::require_dataset("counties-10m.json"));
    const auto users = arc_users(m, "counties");
    // Hartford and Tolland share a border: one arc, once in each ring, in opposite directions.
    const Feature& hartford = feature_with_id(m, "counties", "09003");
    std::size_t shared = 0;
    for (const ArcRef& a : hartford.polygons[0].rings[0].arcs) {
        const auto& u = users.at(a.arc);
        if (u.size() != 2) continue;
        const auto other = u[0].first == "09003" ? u[1] : u[0];
        if (other.first != "09013") continue;
        ++shared;
        EXPECT_NE(u[0].second, u[1].second) << "arc " << a.arc;
    }
    EXPECT_GE(shared, 1u);
    // Across the country, most arcs are such two-sided borders.
    std::size_t two_sided = 0;
    for (const auto& [arc, u] : users) two_sided += u.size() == 2 && u[0].first != u[1].first;
    EXPECT_GT(two_sided, 9000u);
    // The state border reuses the county arcs: every Connecticut arc belongs to a CT county.
    for (const Polygon& p : feature_with_id(m, "states", "09").polygons)
        for (const Ring& r : p.rings)
            for (const ArcRef& a : r.arcs) {
                const auto& u = users.at(a.arc);
                EXPECT_TRUE(std::any_of(u.begin(), u.end(),
                                        [](const auto& x) { return x.first.rfind("09", 0) == 0; }))
                    << "arc " << a.arc;
            }
}

TEST(MapData, UsAtlasRingsOneQuantumShortOfClosedAreClosedWithTheirOneStepArc) {
    // Two rings of counties-10m.json end one quantisation step (about 95 m) from where they
    // start; the one-step arc 5500 that closes them is in the file, shared with Kentucky.
    const MapData m = read_topojson(test::require_dataset("counties-10m.json"));
    ASSERT_EQ(m.warnings.size(), 2u);
    EXPECT_NE(m.warnings[0].find("object 'states' feature 19 (id 17): ring 0 of polygon 0 was "
                                 "one quantisation step short of closed"),
              std::string::npos)
        << m.warnings[0];
    EXPECT_NE(m.warnings[0].find("closed with arc 5500 reversed"), std::string::npos);
    EXPECT_NE(m.warnings[1].find("object 'nation' feature 0"), std::string::npos) << m.warnings[1];
    EXPECT_EQ(m.arcs.size(), 9869u);
    const Feature& illinois = feature_with_id(m, "states", "17");
    EXPECT_EQ(illinois.polygons[0].rings[0].arcs.back(), (ArcRef{5500, true}));
    const Feature& kentucky = feature_with_id(m, "states", "21");
    bool kentucky_uses_5500 = false;
    for (const Polygon& p : kentucky.polygons)
        for (const Ring& r : p.rings)
            for (const ArcRef& a : r.arcs) kentucky_uses_5500 |= a.arc == 5500;
    EXPECT_TRUE(kentucky_uses_5500);
}

TEST(MapData, UsAtlasStatesAndNationFilesRead) {
    const MapData states = read_map(test::require_dataset("states-10m.json"));
    EXPECT_EQ(layer(states, "states").size(), 56u);
    EXPECT_EQ(layer(states, "nation").size(), 1u);
    EXPECT_LE(states.warnings.size(), 2u);
    const MapData nation = read_map(test::require_dataset("nation-10m.json"));
    EXPECT_EQ(nation.layers, (std::vector<std::string>{"nation"}));
    EXPECT_EQ(layer(nation, "nation").size(), 1u);
    EXPECT_TRUE(looks_like_map(test::require_dataset("counties-10m.json")));
}

// ---- small TopoJSON -------------------------------------------------------------------------

// Two unit squares side by side sharing the arc x = 1 (quantised, scale 1, translate 10,20).
const char* const two_squares = R"({"type":"Topology",
  "transform":{"scale":[1,1],"translate":[10,20]},
  "arcs":[[[1,0],[0,1]],
          [[1,1],[-1,0],[0,-1],[1,0]],
          [[1,0],[1,0],[0,1],[-1,0]]],
  "objects":{"squares":{"type":"GeometryCollection","geometries":[
    {"type":"Polygon","arcs":[[0,1]],"id":"W","properties":{"n":6,"f":6.0,"h":2.5,"b":true,
      "z":null,"s":"x","big":12345678901}},
    {"type":"Polygon","arcs":[[2,-1]],"id":7},
    {"type":"LineString","arcs":[0]},
    {"type":"MultiLineString","arcs":[[0],[-1]]},
    {"type":"Point","coordinates":[1,2],"id":"P","properties":{"k":"v"}},
    {"type":null,"id":"N"}]}}})";

TEST(MapData, TopoJsonQuantisedArcsAreDeltaDecodedThenScaled) {
    test::TempDir dir;
    const MapData m = read_topojson(write_file(dir, "squares.json", two_squares));
    ASSERT_EQ(m.arcs.size(), 3u);
    EXPECT_EQ(m.arcs[0], (std::vector<LonLat>{{11, 20}, {11, 21}}));
    EXPECT_EQ(m.arcs[2], (std::vector<LonLat>{{11, 20}, {12, 20}, {12, 21}, {11, 21}}));
    EXPECT_EQ(m.points({0, true}), (std::vector<LonLat>{{11, 21}, {11, 20}}));
    ASSERT_EQ(m.features.size(), 6u);
    const Feature& east = m.features[1];
    EXPECT_EQ(east.id, "7");
    ASSERT_EQ(east.polygons.size(), 1u);
    EXPECT_EQ(east.polygons[0].rings[0].arcs, (std::vector<ArcRef>{{2, false}, {0, true}}));
    EXPECT_EQ(m.ring_points(east.polygons[0].rings[0]),
              (std::vector<LonLat>{{11, 20}, {12, 20}, {12, 21}, {11, 21}, {11, 20}}));
}

TEST(MapData, TopoJsonPropertiesAndIdsBecomeText) {
    test::TempDir dir;
    const MapData m = read_topojson(write_file(dir, "squares.json", two_squares));
    const Feature& west = m.features[0];
    EXPECT_EQ(west.layer, "squares");
    EXPECT_EQ(west.id, "W");
    EXPECT_EQ(west.properties, (std::map<std::string, std::string>{{"n", "6"},
                                                                   {"f", "6"},
                                                                   {"h", "2.5"},
                                                                   {"b", "true"},
                                                                   {"z", ""},
                                                                   {"s", "x"},
                                                                   {"big", "12345678901"}}));
}

TEST(MapData, TopoJsonLinesPointsAndNullGeometriesAreKept) {
    test::TempDir dir;
    const MapData m = read_topojson(write_file(dir, "squares.json", two_squares));
    EXPECT_EQ(m.features[2].lines, (std::vector<std::vector<ArcRef>>{{{0, false}}}));
    EXPECT_EQ(m.features[3].lines, (std::vector<std::vector<ArcRef>>{{{0, false}}, {{0, true}}}));
    // A point has no shape fovea draws, but the feature and its properties stay.
    EXPECT_EQ(m.features[4].id, "P");
    EXPECT_TRUE(m.features[4].polygons.empty() && m.features[4].lines.empty());
    EXPECT_EQ(m.features[4].properties.at("k"), "v");
    EXPECT_EQ(m.features[5].id, "N");
    EXPECT_TRUE(m.features[5].polygons.empty() && m.features[5].lines.empty());
}

TEST(MapData, TopoJsonWithoutTransformKeepsPlainCoordinates) {
    test::TempDir dir;
    const auto path = write_file(dir, "plain.topojson", R"({"type":"Topology",
      "arcs":[[[-72.5,41.5],[-72.0,41.5],[-72.0,42.0],[-72.5,41.5]]],
      "objects":{"one":{"type":"MultiPolygon","arcs":[[[0]]],"id":"single"}}})");
    const MapData m = read_map(path);
    ASSERT_EQ(m.features.size(), 1u);
    EXPECT_EQ(m.features[0].id, "single");
    EXPECT_EQ(m.arcs[0][1], (LonLat{-72.0, 41.5}));
    EXPECT_EQ(m.ring_points(m.features[0].polygons[0].rings[0]).size(), 4u);
}

TEST(MapData, TopoJsonClosesARingOneQuantumShortButRefusesTwo) {
    test::TempDir dir;
    // A triangle whose last arc stops one step (0.5°) short of the start, with and without
    // the one-step arc in the file.
    const auto topology = [](const std::string& last, const std::string& extra) {
        return R"({"type":"Topology","transform":{"scale":[0.5,0.5],"translate":[0,0]},
          "arcs":[[[0,0],[10,0]],[[10,0],[-10,10]],[[0,10],)" +
               last + "]" + extra + R"(],
          "objects":{"t":{"type":"Polygon","arcs":[[0,1,2]],"id":"tri"}}})";
    };
    const MapData shared =
        read_topojson(write_file(dir, "a.json", topology("[0,-9]", R"(,[[0,0],[0,1]])")));
    ASSERT_EQ(shared.warnings.size(), 1u);
    EXPECT_NE(shared.warnings[0].find("object 't': ring 0 of polygon 0 was one quantisation "
                                      "step short of closed (lon 0, lat 0.5) -> (lon 0, lat 0); "
                                      "closed with arc 3 reversed"),
              std::string::npos)
        << shared.warnings[0];
    const auto ring = shared.ring_points(shared.features[0].polygons[0].rings[0]);
    EXPECT_EQ(ring.front(), ring.back());

    const MapData added = read_topojson(write_file(dir, "b.json", topology("[0,-9]", "")));
    ASSERT_EQ(added.arcs.size(), 4u);
    EXPECT_EQ(added.arcs[3], (std::vector<LonLat>{{0, 0.5}, {0, 0}}));
    EXPECT_NE(added.warnings.at(0).find("closed with a new arc 3"), std::string::npos);

    const auto far = write_file(dir, "c.json", topology("[0,-8]", ""));
    EXPECT_NE(format_error(far).find("object 't': ring 0 of polygon 0 is not closed"),
              std::string::npos)
        << format_error(far);
}

// A TopoJSON with one object holding `geometry`, over one closed arc and one open arc.
std::string topology_with(const std::string& geometry, const std::string& extra_arc = "") {
    return R"({"type":"Topology","arcs":[[[0,0],[1,0],[1,1],[0,0]],[[0,0],[2,2]])" + extra_arc +
           R"(],"objects":{"things":{"type":"GeometryCollection","geometries":[
           {"type":"Polygon","arcs":[[0]],"id":"ok"},)" +
           geometry + "]}}}";
}

TEST(MapData, TopoJsonRefusesBrokenFilesNamingFileFeatureAndField) {
    test::TempDir dir;
    const auto check = [&](const std::string& text, const std::string& expected) {
        const auto path = write_file(dir, "bad.json", text);
        const std::string message = format_error(path);
        EXPECT_NE(message.find(path.string() + ": "), std::string::npos) << message;
        EXPECT_NE(message.find(expected), std::string::npos) << message;
    };
    check(R"({"type":"Topology","arcs":[[[0,0],[1,1]],)", "broken JSON: ");
    check(R"({"type":"Topology","arcs":[[[0,0],[1,1]],)", "parse error");
    check(R"({"type":"Topology","objects":{}})", "missing \"arcs\"");
    check(R"({"type":"Topology","arcs":[]})", "missing \"objects\"");
    check(topology_with(R"({"type":"Polygon","arcs":[[5]],"id":"09003"})"),
          "object 'things' feature 1 (id 09003): arc index 5 out of range (2 arcs)");
    check(topology_with(R"({"type":"Polygon","arcs":[[-3]],"id":"09003"})"),
          "object 'things' feature 1 (id 09003): arc index -3 out of range (2 arcs)");
    check(topology_with(R"({"type":"LineString","arcs":[2],"id":"s"})", R"(,[[3,3]])"),
          "feature 1 (id s): arc 2: has 1 point(s); an arc needs at least 2");
    check(topology_with(R"({"type":"LineString","arcs":[2]})", R"(,[[3,3],[190,3]])"),
          "feature 1: arc 2: point 1 (lon 190, lat 3) is outside lon [-180, 180]");
    check(topology_with(R"({"type":"Polygon","arcs":[[1]],"id":7})"),
          "feature 1 (id 7): ring 0 of polygon 0 is not closed: it starts at (lon 0, lat 0) "
          "but ends at (lon 2, lat 2)");
    check(topology_with(R"({"type":"Polygon","arcs":[[0,-2]],"id":7})"),
          "feature 1 (id 7): ring 0 of polygon 0: arcs do not chain: arc 0 ends at (lon 0, "
          "lat 0) but arc 1 starts at (lon 2, lat 2)");
    check(topology_with(R"({"type":"Circle","arcs":[[0]],"id":"c"})"),
          "object 'things' feature 1 (id c): unknown geometry type 'Circle'");
    check(topology_with(R"({"type":"Polygon","id":"c"})"), "Polygon has no \"arcs\" array");
    // An arc out of range after the transform, though no feature uses it.
    check(R"({"type":"Topology","transform":{"scale":[1,1],"translate":[170,0]},
             "arcs":[[[0,0],[5,91]]],"objects":{}})",
          "arc 0: point 1 (lon 175, lat 91) is outside lon [-180, 180] / lat [-90, 90]");
}

// ---- GeoJSON -------------------------------------------------------------------------------

TEST(MapData, GeoJsonRingsAndLinesBecomeTheirOwnArcs) {
    test::TempDir dir;
    const auto path = write_file(dir, "ct_towns.geojson", R"({"type":"FeatureCollection",
      "features":[
        {"type":"Feature","id":"a","properties":{"pop":120.5},
         "geometry":{"type":"Polygon","coordinates":[
           [[0,0],[4,0],[4,4],[0,4],[0,0]],[[1,1],[1,2],[2,2],[1,1]]]}},
        {"type":"Feature","id":3,"properties":null,
         "geometry":{"type":"MultiLineString","coordinates":[[[0,0],[1,1]],[[2,2],[3,3,10]]]}},
        {"type":"Feature","properties":{"only":"props"},"geometry":null},
        {"type":"Feature","geometry":{"type":"GeometryCollection","geometries":[
           {"type":"LineString","coordinates":[[5,5],[6,6]]},
           {"type":"MultiPoint","coordinates":[[5,5]]}]}}]})");
    const MapData m = read_map(path);
    EXPECT_EQ(m.layers, (std::vector<std::string>{"ct_towns"}));
    ASSERT_EQ(m.features.size(), 4u);
    EXPECT_EQ(m.arcs.size(), 5u);
    const Feature& a = m.features[0];
    EXPECT_EQ(a.layer, "ct_towns");
    EXPECT_EQ(a.properties.at("pop"), "120.5");
    ASSERT_EQ(a.polygons.size(), 1u);
    ASSERT_EQ(a.polygons[0].rings.size(), 2u);
    EXPECT_EQ(m.ring_points(a.polygons[0].rings[1]),
              (std::vector<LonLat>{{1, 1}, {1, 2}, {2, 2}, {1, 1}}));
    EXPECT_EQ(m.features[1].id, "3");
    ASSERT_EQ(m.features[1].lines.size(), 2u);
    EXPECT_EQ(m.points(m.features[1].lines[1][0]), (std::vector<LonLat>{{2, 2}, {3, 3}}));
    EXPECT_EQ(m.features[2].properties.at("only"), "props");
    EXPECT_EQ(m.features[3].lines.size(), 1u);
}

TEST(MapData, GeoJsonBareFeatureAndGeometryRead) {
    test::TempDir dir;
    const MapData f = read_geojson(write_file(dir, "one.json", R"({"type":"Feature","id":"x",
      "geometry":{"type":"LineString","coordinates":[[0,0],[1,1]]},"properties":{}})"));
    ASSERT_EQ(f.features.size(), 1u);
    EXPECT_EQ(f.features[0].id, "x");
    const MapData g = read_geojson(write_file(dir, "bare.json", R"({"type":"MultiPolygon",
      "coordinates":[[[[0,0],[1,0],[1,1],[0,0]]],[[[5,5],[6,5],[6,6],[5,5]]]]})"));
    ASSERT_EQ(g.features.size(), 1u);
    EXPECT_EQ(g.features[0].polygons.size(), 2u);
    EXPECT_EQ(g.features[0].layer, "bare");
}

TEST(MapData, GeoJsonRefusesBrokenFilesNamingFileFeatureAndField) {
    test::TempDir dir;
    const auto check = [&](const std::string& geometry, const std::string& expected) {
        const auto path = write_file(dir, "bad.geojson",
                                     R"({"type":"FeatureCollection","features":[
          {"type":"Feature","id":"fine","geometry":null},
          {"type":"Feature","id":"09003","geometry":)" +
                                         geometry + "}]}");
        const std::string message = format_error(path);
        EXPECT_NE(message.find(path.string() + ": feature 1 (id 09003): "), std::string::npos)
            << message;
        EXPECT_NE(message.find(expected), std::string::npos) << message;
    };
    check(R"({"type":"Polygon","coordinates":[[[0,0],[1,0],[1,1],[0,1]]]})",
          "ring 0 of polygon 0 is not closed: it starts at (lon 0, lat 0) but ends at (lon 0, "
          "lat 1)");
    check(R"({"type":"Polygon","coordinates":[[[0,0],[1,0],[0,0]]]})",
          "ring 0 of polygon 0 has 3 position(s); it needs at least 4");
    check(R"({"type":"MultiPolygon","coordinates":[[[[0,0],[1,0],[1,1],[0,0]]],
                                                    [[[0,0],[1,0],[1,95],[0,0]]]]})",
          "ring 0 of polygon 1: point 2 (lon 1, lat 95) is outside lon [-180, 180]");
    check(R"({"type":"LineString","coordinates":[[-181,0],[0,0]]})",
          "line 0: point 0 (lon -181, lat 0) is outside");
    check(R"({"type":"LineString","coordinates":[[0,0]]})",
          "line 0 has 1 position(s); it needs at least 2");
    check(R"({"type":"Triangle","coordinates":[]})", "unknown geometry type 'Triangle'");
    check(R"({"type":"LineString","coordinates":[[0,"a"],[0,0]]})",
          "line 0: position 0 is not [lon, lat]");

    const auto broken = write_file(dir, "broken.geojson", R"({"type":"Feature",)");
    EXPECT_NE(format_error(broken).find(broken.string() + ": broken JSON: "), std::string::npos)
        << format_error(broken);
    const auto not_geo = write_file(dir, "other.json", R"({"name":"no type"})");
    EXPECT_NE(format_error(not_geo).find("not GeoJSON"), std::string::npos);
    EXPECT_NE(format_error(dir / "missing.json").find("cannot open"), std::string::npos);
}

TEST(MapData, LooksLikeMapReadsOnlyTheTopLevelType) {
    test::TempDir dir;
    EXPECT_TRUE(looks_like_map(write_file(dir, "a.json", two_squares)));
    EXPECT_TRUE(looks_like_map(write_file(dir, "b.GeoJSON", R"({"type":"FeatureCollection"})")));
    // "type" after a large member, and nested "type" keys before the top-level one.
    EXPECT_TRUE(looks_like_map(write_file(
        dir, "c.topojson",
        R"({"objects":{"x":{"type":"Nope"}},"arcs":[[[0,0],[1,1]]],"type":"Topology"})")));
    EXPECT_FALSE(looks_like_map(write_file(dir, "d.json", R"({"meta":{"type":"Polygon"}})")));
    EXPECT_FALSE(looks_like_map(write_file(dir, "e.json", R"({"type":"Volume"})")));
    EXPECT_FALSE(looks_like_map(write_file(dir, "f.json", R"([{"type":"Feature"}])")));
    EXPECT_FALSE(looks_like_map(write_file(dir, "g.json", R"({"type":)")));
    EXPECT_FALSE(looks_like_map(write_file(dir, "h.txt", R"({"type":"Topology"})")));
    EXPECT_FALSE(looks_like_map(dir / "missing.json"));
}

}  // namespace
}  // namespace fovea::common::geo
