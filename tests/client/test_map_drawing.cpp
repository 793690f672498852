// Map drawing: PNG, SVG and RGBA rasters through Cairo, the lines as GeoJSON (issue 5).

#include <cairo.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "client/map/map_drawing.hpp"
#include "common/util/errors.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client::map {
namespace {

std::string read_file(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string format_error(auto&& f) {
    try {
        f();
    } catch (const common::FormatError& e) {
        return e.what();
    }
    return "no error";
}

// A style without the fisheye circle, so every mark on the canvas comes from the map.
DrawStyle plain_style(int size_px) {
    DrawStyle style;
    style.size_px = size_px;
    style.draw_circle = false;
    return style;
}

struct Pixel {
    int r, g, b, a;
};

Pixel pixel_at(const std::vector<std::uint8_t>& rgba, int size_px, int x, int y) {
    const std::size_t i = (static_cast<std::size_t>(y) * size_px + x) * 4;
    return {rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3]};
}

// One horizontal line through the centres of pixel row `row`, from x0 to x1.
PlanarMap horizontal_line(double row, double x0, double x1, const std::string& layer = "") {
    PlanarMap map;
    map.lines.push_back({{x0, row + 0.5}, {x1, row + 0.5}});
    map.line_layers.push_back(layer);
    return map;
}

// Two unit squares side by side sharing their middle border, stored once:
//   line 0: the left square's outer edges, line 1: the shared border, line 2: the right's.
PlanarMap two_squares() {
    PlanarMap map;
    map.lines = {
        {{20, 10}, {10, 10}, {10, 20}, {20, 20}},
        {{20, 20}, {20, 10}},
        {{20, 10}, {30, 10}, {30, 20}, {20, 20}},
    };
    map.line_layers = {"counties", "counties", "counties"};
    map.regions = {
        {"A", {{0, false}, {1, false}}},
        {"B", {{2, false}, {1, true}}},
    };
    return map;
}

TEST(MapDrawing, PngHasTheCanvasSizeInItsHeader) {
    test::TempDir dir;
    DrawStyle style;
    style.size_px = 77;
    write_png(two_squares(), style, dir / "map.png");
    const std::string bytes = read_file(dir / "map.png");
    ASSERT_GE(bytes.size(), 24u);
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(bytes.substr(12, 4), "IHDR");
    auto be32 = [&](std::size_t at) {
        std::uint32_t v = 0;
        for (std::size_t k = 0; k < 4; ++k)
            v = (v << 8) | static_cast<unsigned char>(bytes[at + k]);
        return v;
    };
    EXPECT_EQ(be32(16), 77u);  // width
    EXPECT_EQ(be32(20), 77u);  // height
}

TEST(MapDrawing, RgbaHasOneOpaquePixelPerCanvasPixel) {
    const auto rgba = render_rgba(two_squares(), plain_style(40));
    ASSERT_EQ(rgba.size(), 40u * 40u * 4u);
    for (std::size_t i = 3; i < rgba.size(); i += 4) ASSERT_EQ(rgba[i], 255) << "byte " << i;
}

TEST(MapDrawing, PixelsOnALineAreDarkAndPixelsFarFromLinesAreTheBackground) {
    const int n = 64;
    const auto rgba = render_rgba(horizontal_line(20, 5, 59), plain_style(n));
    for (int x = 10; x < 55; ++x) {
        const Pixel on = pixel_at(rgba, n, x, 20);
        EXPECT_LT(on.r, 60) << "x " << x;
        EXPECT_LT(on.g, 60) << "x " << x;
        EXPECT_LT(on.b, 60) << "x " << x;
        const Pixel far = pixel_at(rgba, n, x, 40);
        EXPECT_EQ(far.r, 255);
        EXPECT_EQ(far.g, 255);
        EXPECT_EQ(far.b, 255);
    }
    // The row is one pixel wide: its neighbours stay (almost) untouched.
    EXPECT_GT(pixel_at(rgba, n, 30, 18).r, 250);
    EXPECT_GT(pixel_at(rgba, n, 30, 22).r, 250);
}

TEST(MapDrawing, AntiAliasingGivesIntermediateGraysAtADiagonalEdge) {
    const int n = 64;
    PlanarMap map;
    map.lines.push_back({{4, 7}, {60, 45}});  // a slope that is not a multiple of 45 degrees
    map.line_layers.push_back("");
    const auto rgba = render_rgba(map, plain_style(n));
    int intermediate = 0;
    int dark = 0;
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
            const int r = pixel_at(rgba, n, x, y).r;
            if (r > 40 && r < 215) ++intermediate;
            if (r <= 40) ++dark;
        }
    }
    // Without anti-aliasing every pixel would be line or background.
    EXPECT_GT(intermediate, 40);
    EXPECT_GT(intermediate + dark, 50);
}

TEST(MapDrawing, LayerStylesChangeColourAndWidth) {
    const int n = 64;
    PlanarMap map = horizontal_line(10, 5, 59, "roads");
    map.lines.push_back({{5, 40.5}, {59, 40.5}});
    map.line_layers.push_back("rivers");
    DrawStyle style = plain_style(n);
    style.layer_color["rivers"] = {0, 0, 1};
    style.layer_width["rivers"] = 7;
    const auto rgba = render_rgba(map, style);

    const Pixel road = pixel_at(rgba, n, 30, 10);
    EXPECT_LT(road.r, 60);
    EXPECT_LT(road.b, 60);
    const Pixel river = pixel_at(rgba, n, 30, 40);
    EXPECT_LT(river.r, 20);
    EXPECT_LT(river.g, 20);
    EXPECT_GT(river.b, 235);
    // Three pixels off the river's axis is still inside its 7-pixel stroke.
    const Pixel bank = pixel_at(rgba, n, 30, 43);
    EXPECT_GT(bank.b, 235);
    EXPECT_LT(bank.r, 20);
    // The road keeps the default width: three pixels off it is the background.
    EXPECT_EQ(pixel_at(rgba, n, 30, 13).r, 255);
}

TEST(MapDrawing, RegionsAreFilledOnlyWhenAsked) {
    const int n = 40;
    DrawStyle style = plain_style(n);
    EXPECT_EQ(pixel_at(render_rgba(two_squares(), style), n, 15, 15).r, 255);

    style.fill_regions = true;
    const auto rgba = render_rgba(two_squares(), style);
    for (std::size_t region = 0; region < 2; ++region) {
        const int x = region == 0 ? 15 : 25;
        const Pixel p = pixel_at(rgba, n, x, 15);
        const auto expected = region_fill_color(region);
        EXPECT_NEAR(p.r, expected[0] * 255, 1.5) << "region " << region;
        EXPECT_NEAR(p.g, expected[1] * 255, 1.5) << "region " << region;
        EXPECT_NEAR(p.b, expected[2] * 255, 1.5) << "region " << region;
    }
    // Outside both squares stays the background.
    EXPECT_EQ(pixel_at(rgba, n, 35, 35).r, 255);
}

TEST(MapDrawing, RegionFillsArePaleAndDifferBetweenNeighbours) {
    for (std::size_t i = 0; i < 50; ++i) {
        const auto c = region_fill_color(i);
        const auto d = region_fill_color(i + 1);
        double diff = 0;
        for (int k = 0; k < 3; ++k) {
            EXPECT_GT(c[k], 0.7) << "region " << i;
            EXPECT_LE(c[k], 1.0) << "region " << i;
            diff += std::abs(c[k] - d[k]);
        }
        EXPECT_GT(diff, 0.05) << "regions " << i << " and " << i + 1;
    }
}

TEST(MapDrawing, TheFisheyeCircleIsDrawnOnlyWhenAsked) {
    const int n = 64;
    PlanarMap empty;
    DrawStyle style = plain_style(n);
    EXPECT_EQ(pixel_at(render_rgba(empty, style), n, n / 2, 0).r, 255);
    style.draw_circle = true;
    const auto rgba = render_rgba(empty, style);
    // The circle touches the canvas edges at their midpoints and leaves the corners alone.
    EXPECT_LT(pixel_at(rgba, n, n / 2, 0).r, 200);
    EXPECT_LT(pixel_at(rgba, n, 0, n / 2).r, 200);
    EXPECT_EQ(pixel_at(rgba, n, 0, 0).r, 255);
    EXPECT_EQ(pixel_at(rgba, n, n / 2, n / 2).r, 255);
}

TEST(MapDrawing, PngDecodesToTheRasterOfRenderRgba) {
    test::TempDir dir;
    DrawStyle style = plain_style(48);
    style.fill_regions = true;
    style.draw_circle = true;
    write_png(two_squares(), style, dir / "map.png");
    const auto expected = render_rgba(two_squares(), style);

    // Read back with Cairo itself, an independent PNG decoder for this purpose.
    cairo_surface_t* png = cairo_image_surface_create_from_png((dir / "map.png").c_str());
    ASSERT_EQ(cairo_surface_status(png), CAIRO_STATUS_SUCCESS);
    ASSERT_EQ(cairo_image_surface_get_width(png), 48);
    ASSERT_EQ(cairo_image_surface_get_height(png), 48);
    const unsigned char* data = cairo_image_surface_get_data(png);
    const int stride = cairo_image_surface_get_stride(png);
    int differing = 0;
    for (int y = 0; y < 48; ++y) {
        for (int x = 0; x < 48; ++x) {
            std::uint32_t p;
            std::memcpy(&p, data + y * stride + 4 * x, 4);
            const Pixel want = pixel_at(expected, 48, x, y);
            // Opaque everywhere, so the premultiplied words hold the colour as it is.
            if (static_cast<int>(p >> 24) != want.a ||
                static_cast<int>((p >> 16) & 255) != want.r ||
                static_cast<int>((p >> 8) & 255) != want.g || static_cast<int>(p & 255) != want.b)
                ++differing;
        }
    }
    cairo_surface_destroy(png);
    EXPECT_EQ(differing, 0);
}

TEST(MapDrawing, SvgIsAnXmlDocumentWithAPath) {
    test::TempDir dir;
    DrawStyle style;
    style.size_px = 128;
    style.fill_regions = true;
    write_svg(two_squares(), style, dir / "map.svg");
    const std::string text = read_file(dir / "map.svg");
    EXPECT_EQ(text.rfind("<?xml", 0), 0u) << text.substr(0, 80);
    EXPECT_NE(text.find("<svg"), std::string::npos);
    EXPECT_NE(text.find("<path"), std::string::npos);
    EXPECT_NE(text.find("width=\"128"), std::string::npos);
    // The document ends with its root element's closing tag.
    const auto last = text.find_last_not_of(" \n\r\t");
    ASSERT_NE(last, std::string::npos);
    EXPECT_EQ(text.substr(last - 5, 6), "</svg>");
}

TEST(MapDrawing, GeoJsonHasOneFeaturePerLineWithItsCoordinatesAndRegions) {
    test::TempDir dir;
    PlanarMap map = two_squares();
    map.lines[0][0] = {20.0004, 10.12345};  // also the region's start: rounds to 3 decimals
    write_lines_geojson(map, dir / "lines.geojson");
    const std::string text = read_file(dir / "lines.geojson");
    const auto json = nlohmann::json::parse(text);

    EXPECT_EQ(json["type"], "FeatureCollection");
    const auto& features = json["features"];
    ASSERT_EQ(features.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
        const auto& f = features[i];
        EXPECT_EQ(f["type"], "Feature");
        EXPECT_EQ(f["geometry"]["type"], "LineString");
        EXPECT_EQ(f["properties"]["line"], i);
        EXPECT_EQ(f["properties"]["layer"], "counties");
        const auto& coordinates = f["geometry"]["coordinates"];
        ASSERT_EQ(coordinates.size(), map.lines[i].size()) << "line " << i;
        for (std::size_t k = 1; k < coordinates.size(); ++k) {
            EXPECT_DOUBLE_EQ(coordinates[k][0].get<double>(), map.lines[i][k].x);
            EXPECT_DOUBLE_EQ(coordinates[k][1].get<double>(), map.lines[i][k].y);
        }
    }
    EXPECT_DOUBLE_EQ(features[0]["geometry"]["coordinates"][0][0].get<double>(), 20.0);
    EXPECT_DOUBLE_EQ(features[0]["geometry"]["coordinates"][0][1].get<double>(), 10.123);
    EXPECT_EQ(text.find("10.12345"), std::string::npos);
    EXPECT_NE(text.find("10.123"), std::string::npos);

    // The shared border is written once and names both regions; the outer edges one each.
    EXPECT_EQ(features[0]["properties"]["regions"], nlohmann::json::array({"A"}));
    EXPECT_EQ(features[1]["properties"]["regions"], nlohmann::json::array({"A", "B"}));
    EXPECT_EQ(features[2]["properties"]["regions"], nlohmann::json::array({"B"}));
}

TEST(MapDrawing, AFailureToWriteNamesTheFile) {
    test::TempDir dir;
    const auto missing = dir / "no-such-folder";
    const DrawStyle style = plain_style(16);
    for (const std::string name : {"before.png", "before.svg", "before.geojson"}) {
        const auto file = missing / name;
        const std::string message = format_error([&] {
            if (name.ends_with(".png")) write_png(two_squares(), style, file);
            if (name.ends_with(".svg")) write_svg(two_squares(), style, file);
            if (name.ends_with(".geojson")) write_lines_geojson(two_squares(), file);
        });
        EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    }
}

TEST(MapDrawing, ABadStyleOrLineReferenceIsRefused) {
    DrawStyle style = plain_style(0);
    EXPECT_THROW(render_rgba(two_squares(), style), common::UsageError);
    style = plain_style(16);
    style.layer_width["counties"] = 0;
    EXPECT_THROW(render_rgba(two_squares(), style), common::UsageError);

    PlanarMap map = two_squares();
    map.regions[1].boundary.push_back({7, false});
    style = plain_style(16);
    style.fill_regions = true;
    EXPECT_THROW(render_rgba(map, style), common::InvariantError);
    test::TempDir dir;
    EXPECT_THROW(write_lines_geojson(map, dir / "x.geojson"), common::InvariantError);
}

}  // namespace
}  // namespace fovea::client::map
