// What a map picture says besides its lines (client/map/map_labels.hpp, map_drawing.hpp):
// names never overlap and sit inside their regions (GEOS judges), fills follow a property's
// value whatever the stream order, the fisheye's scale agrees with geodesics from
// GeographicLib, and `fovea-client map --fill --names --annotate` draws them against a real
// server on us-atlas.

#include <gtest/gtest.h>

#include <GeographicLib/Geodesic.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>

#include "client/io/image_io.hpp"
#include "client/map/fisheye.hpp"
#include "client/map/line_smoothing.hpp"
#include "client/map/map_drawing.hpp"
#include "client/map/map_labels.hpp"
#include "client/map/map_view.hpp"
#include "common/geo/map_data.hpp"
#include "tests/support/geos_judge.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;
using namespace client::map;

// Every label inside the picture, none overlapping another, each anchor inside its region by
// GEOS, one per (feature, text).
void expect_well_placed(const PlanarMap& map, const std::vector<MapLabel>& labels, int size) {
    for (std::size_t i = 0; i < labels.size(); ++i) {
        const MapLabel& l = labels[i];
        EXPECT_GE(l.box.x0, 0) << l.text;
        EXPECT_GE(l.box.y0, 0) << l.text;
        EXPECT_LE(l.box.x1, size) << l.text;
        EXPECT_LE(l.box.y1, size) << l.text;
        EXPECT_TRUE(geos_ring_contains(ring_of(map, map.regions.at(l.region)), l.anchor))
            << l.text << " at " << l.anchor.x << "," << l.anchor.y;
        for (std::size_t j = 0; j < i; ++j) {
            const LabelBox& a = l.box;
            const LabelBox& b = labels[j].box;
            const bool apart = a.x1 <= b.x0 || b.x1 <= a.x0 || a.y1 <= b.y0 || b.y1 <= a.y0;
            EXPECT_TRUE(apart) << l.text << " overlaps " << labels[j].text;
            EXPECT_FALSE(map.regions[l.region].feature == map.regions[labels[j].region].feature &&
                         l.text == labels[j].text)
                << l.text << " twice";
        }
    }
}

MeasureText cairo_measure(double font_px) {
    return [font_px](const std::string& t) { return label_extent(t, font_px); };
}

// A square region of side s at (x, y), its own four lines.
void add_square(PlanarMap& m, double x, double y, double s, const std::string& name,
                std::uint32_t feature) {
    const auto first = static_cast<std::uint32_t>(m.lines.size());
    m.lines.push_back({{x, y}, {x + s, y}});
    m.lines.push_back({{x + s, y}, {x + s, y + s}});
    m.lines.push_back({{x + s, y + s}, {x, y + s}});
    m.lines.push_back({{x, y + s}, {x, y}});
    for (int k = 0; k < 4; ++k) m.line_layers.push_back("a");
    Region r;
    r.name = name;
    r.feature = feature;
    for (std::uint32_t k = 0; k < 4; ++k) r.boundary.push_back({first + k, false});
    m.regions.push_back(r);
}

TEST(MapLabels, TheLargerRegionWinsAndNoLabelLeavesThePicture) {
    PlanarMap m;
    add_square(m, 10, 10, 200, "Big", 0);
    add_square(m, 90, 100, 30, "Small overlapping name", 1);           // its label meets Big's
    add_square(m, 230, 230, 25, "Edge name that is far too long", 2);  // runs off the picture
    add_square(m, 10, 220, 30, "", 3);                                 // unnamed
    std::vector<std::string> texts;
    for (const auto& r : m.regions) texts.push_back(r.name);
    const auto labels = place_labels(m, texts, cairo_measure(12), 256);
    // Big first, at its middle; the small square's name only where it misses Big's; the long
    // name at the edge nowhere.
    ASSERT_GE(labels.size(), 1u);
    EXPECT_EQ(labels[0].text, "Big");
    EXPECT_NEAR(labels[0].anchor.x, 110, 1e-9);
    EXPECT_NEAR(labels[0].anchor.y, 110, 1e-9);
    for (const auto& l : labels) EXPECT_NE(l.text, "Edge name that is far too long");
    EXPECT_LE(labels.size(), 2u);
    expect_well_placed(m, labels, 256);
    // A reserved box (a legend, the fovea marker) where Big's label would go moves it.
    const LabelBox marker{100, 100, 120, 120};
    const auto moved = place_labels(m, texts, cairo_measure(12), 256, {marker});
    ASSERT_GE(moved.size(), 1u);
    EXPECT_EQ(moved[0].text, "Big");
    for (const auto& l : moved) EXPECT_FALSE(l.box.overlaps(marker)) << l.text;
    expect_well_placed(m, moved, 256);
}

TEST(MapLabels, AConcaveRegionIsLabelledInsideIt) {
    // A U shape: its centroid lies in the notch, outside the region.
    PlanarMap m;
    m.lines.push_back({{0, 0},
                       {300, 0},
                       {300, 200},
                       {200, 200},
                       {200, 40},
                       {100, 40},
                       {100, 200},
                       {0, 200},
                       {0, 0}});
    m.line_layers.push_back("a");
    m.regions.push_back({"U", {{0, false}}, 0});
    const auto p = interior_point(m, m.regions[0]);
    ASSERT_TRUE(p);
    EXPECT_TRUE(geos_ring_contains(ring_of(m, m.regions[0]), *p)) << p->x << "," << p->y;
}

TEST(MapLabels, UsStatesThroughTheFisheyeNeverOverlapAndSitInside) {
    const common::geo::MapData states = common::geo::read_map(require_dataset("states-10m.json"));
    for (const double d : {0.0, 3.0}) {
        const Fisheye fisheye({-98, 39}, d, 1500, 512);
        const PlanarMap view = fisheye_view(states, FeatureFilter::parse("", ""), fisheye);
        ASSERT_GT(view.regions.size(), 20u);
        std::vector<std::string> texts;
        for (const auto& r : view.regions)
            texts.push_back(states.features.at(r.feature).properties.at("name"));
        const auto labels = place_labels(view, texts, cairo_measure(12), 512);
        EXPECT_GE(labels.size(), 10u) << "d " << d;
        expect_well_placed(view, labels, 512);
        // Kansas holds the fovea: the largest region there, so it is named.
        EXPECT_TRUE(std::any_of(labels.begin(), labels.end(),
                                [](const MapLabel& l) { return l.text == "Kansas"; }));
    }
}

TEST(MapFills, EachValueItsPaletteColourWhateverTheOrder) {
    // Five squares apart from each other: the values in sorted order take the palette in turn.
    PlanarMap m;
    for (int i = 0; i < 5; ++i) add_square(m, 10 + 40 * i, 10, 30, "r", std::uint32_t(i));
    const std::vector<std::optional<std::string>> values = {"b", "a", std::nullopt, "c", "a"};
    const auto fills = fills_by_value(m, values);
    ASSERT_EQ(fills.size(), 5u);
    EXPECT_EQ(fills[1], palette_color(0));  // sorted: a, b, c
    EXPECT_EQ(fills[0], palette_color(1));
    EXPECT_EQ(fills[3], palette_color(2));
    EXPECT_EQ(fills[4], fills[1]);
    EXPECT_FALSE(fills[2]);
    const auto reordered = fills_by_value(m, {"a", "c", std::nullopt, "a", "b"});
    EXPECT_EQ(reordered[4], fills[0]) << "b keeps its colour in another order";
    for (std::size_t i = 0; i < 12; ++i)
        for (std::size_t j = 0; j < i; ++j) EXPECT_NE(palette_color(i), palette_color(j));
}

TEST(MapFills, BorderingStatesGetDifferentColoursInAnyRegionOrder) {
    const common::geo::MapData states = common::geo::read_map(require_dataset("states-10m.json"));
    const Fisheye fisheye({-98, 39}, 3, 1500, 512);
    PlanarMap view = fisheye_view(states, FeatureFilter::parse("", ""), fisheye);
    const auto values_of = [&](const PlanarMap& m) {
        std::vector<std::optional<std::string>> v;
        for (const auto& r : m.regions)
            v.push_back(states.features.at(r.feature).properties.at("name"));
        return v;
    };
    const auto fills = fills_by_value(view, values_of(view));
    // Regions that share a line (a border stored once) and name different states.
    std::map<std::uint32_t, std::vector<std::size_t>> users;
    for (std::size_t i = 0; i < view.regions.size(); ++i)
        for (const auto& ref : view.regions[i].boundary) users[ref.line].push_back(i);
    int borders = 0;
    const auto values = values_of(view);
    for (const auto& [line, rs] : users) {
        for (const std::size_t a : rs) {
            for (const std::size_t b : rs) {
                if (a == b || values[a] == values[b]) continue;
                EXPECT_NE(fills[a], fills[b]) << *values[a] << " and " << *values[b];
                ++borders;
            }
        }
    }
    EXPECT_GT(borders, 40);
    std::map<std::string, std::array<double, 3>> colour;
    for (std::size_t i = 0; i < values.size(); ++i) colour[*values[i]] = *fills[i];
    std::reverse(view.regions.begin(), view.regions.end());
    const auto reversed = fills_by_value(view, values_of(view));
    const auto reversed_values = values_of(view);
    for (std::size_t i = 0; i < reversed.size(); ++i)
        EXPECT_EQ(*reversed[i], colour.at(*reversed_values[i])) << *reversed_values[i];
}

TEST(MapFills, ThePixelsInsideARegionAreItsColour) {
    PlanarMap m;
    add_square(m, 20, 20, 80, "one", 0);
    add_square(m, 120, 20, 80, "two", 1);
    DrawStyle style;
    style.size_px = 220;
    style.region_colors = fills_by_value(m, {"x", "y"});
    const auto rgba = render_rgba(m, style);
    const auto at = [&](int x, int y) {
        const std::size_t i = 4 * (std::size_t(y) * 220 + x);
        return std::array<int, 3>{rgba[i], rgba[i + 1], rgba[i + 2]};
    };
    const auto to8 = [](const std::array<double, 3>& c) {
        return std::array<int, 3>{int(std::lround(c[0] * 255)), int(std::lround(c[1] * 255)),
                                  int(std::lround(c[2] * 255))};
    };
    EXPECT_EQ(at(60, 60), to8(palette_color(0)));
    EXPECT_EQ(at(160, 60), to8(palette_color(1)));
    EXPECT_EQ(at(110, 150), (std::array<int, 3>{255, 255, 255})) << "outside: background";
}

TEST(FisheyeScale, GroundAtARadiusIsTheGeodesicDistanceOfThePointsMappedThere) {
    const double lon = -72.6851, lat = 41.7637;
    for (const double d : {0.0, 3.0, 6.0}) {
        const Fisheye fisheye({lon, lat}, d, 150, 512);
        for (const double azimuth : {0.0, 90.0, 225.0}) {
            for (const double s : {0.0, 5e3, 40e3, 100e3, 149e3}) {
                // Ground point s metres away by GeographicLib, mapped forward by the fisheye.
                double plat = 0, plon = 0;
                GeographicLib::Geodesic::WGS84().Direct(lat, lon, azimuth, s, plat, plon);
                const Point2 p = fisheye.map({plon, plat});
                const double rho = std::hypot(p.x - 256, p.y - 256);
                EXPECT_NEAR(fisheye.ground_m_at_radius(rho), s, 1e-3)
                    << "d " << d << " azimuth " << azimuth << " s " << s;
            }
        }
        // A bar at the fovea covers d + 1 times less ground than undistorted, (d + 1)² times
        // less than at the rim (in the limit of a short bar).
        const auto ticks = fisheye_scale(fisheye, 0.01, {0, 256 - 0.01});
        const double plain_km = 0.01 * 150 / 256;
        EXPECT_NEAR(ticks[0].km * (d + 1), plain_km, plain_km * 1e-3) << d;
        EXPECT_NEAR(ticks[1].km / ticks[0].km, (d + 1) * (d + 1), (d + 1) * (d + 1) * 1e-3) << d;
    }
}

TEST(MapCommand, FillsNamesAndTheFoveaAgainstARealServer) {
    TempDir data, out;
    fs::create_symlink(require_dataset("states-10m.json"), data / "states-10m.json");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string()});
    const std::string base = std::string(FOVEA_CLIENT_PATH) +
                             " map --server 127.0.0.1:" + std::to_string(server.port()) +
                             " --dataset states-10m --fovea -98,39 --extent-km 1500 --size 400";
    const std::string cmd = base + " --fill name --names name --annotate --out " +
                            out.path().string() + " > " + (out / "log").string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(out / "log");
    const auto j = nlohmann::json::parse(slurp(out / "map.json"));
    ASSERT_GE(j["labels"].size(), 8u);
    std::vector<LabelBox> boxes;
    for (const auto& l : j["labels"]) {
        const LabelBox b{l["box"][0], l["box"][1], l["box"][2], l["box"][3]};
        for (const auto& o : boxes) EXPECT_FALSE(b.overlaps(o)) << l["text"];
        boxes.push_back(b);
        // Clear of the fovea marker at the centre.
        EXPECT_FALSE(b.overlaps({190, 190, 210, 210})) << l["text"];
    }
    const client::Image picture = client::read_image(out / "after.png");
    ASSERT_EQ(picture.width, 400);
    // The fovea marker: red arms beside the centre.
    const float* arm = picture.pixel(200 + 6, 200);
    EXPECT_GT(arm[0], 0.6f);
    EXPECT_LT(arm[1], 0.3f);
    // Without --fill/--names/--annotate the picture is the plain one (no fills at the centre).
    const std::string plain =
        base + " --out " + (out / "plain").string() + " > " + (out / "log2").string() + " 2>&1";
    ASSERT_EQ(std::system(plain.c_str()), 0) << slurp(out / "log2");
    const client::Image p = client::read_image(out / "plain" / "after.png");
    EXPECT_EQ(p.pixel(200 + 6, 200)[0], 1.0f);
    EXPECT_EQ(p.pixel(200 + 6, 200)[1], 1.0f);
    // A property no feature has is named with the ones there are.
    const std::string bad = base + " --fill state --out " + (out / "bad").string() + " > " +
                            (out / "log3").string() + " 2>&1";
    EXPECT_NE(std::system(bad.c_str()), 0);
    EXPECT_NE(slurp(out / "log3").find("--fill 'state'"), std::string::npos) << slurp(out / "log3");
    EXPECT_NE(slurp(out / "log3").find("name"), std::string::npos);
}

}  // namespace
}  // namespace fovea::test
