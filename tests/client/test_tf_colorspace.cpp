// ParaView's ColorSpace: our colours between the points against VTK's own
// vtkColorTransferFunction, evaluated by scripts/make-tf-reference.py on ParaView's shipped
// presets (tests/data/tf_reference/).

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "client/render/transfer_function.hpp"
#include "common/util/errors.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

std::filesystem::path reference_dir() { return test::test_data_dir() / "tf_reference"; }

nlohmann::json read_json(const std::filesystem::path& path) {
    return nlohmann::json::parse(test::slurp(path));
}

// VTK computes in double; TfSample holds float. Our double result rounded to float is within
// half a float ulp (2^-25 near 1) of VTK's double when the arithmetic agrees, so one ulp at 1
// (2^-23, about 1.2e-7) bounds it with room for the last bits of libm's pow and cbrt — any
// real difference in the formulas (a constant, a branch, the hue path) is 1e-4 or more.
constexpr double tolerance = std::numeric_limits<float>::epsilon();
// VTK returns a point's own colour through the space's round trip (see evaluate); we return it
// as written. The two differ by VTK's rounding of its sRGB matrices: up to 2e-4 on these
// presets (in dark colours), a twentieth of an 8-bit step.
constexpr double round_trip = 5e-4;

struct Case {
    const char* stem;
    ColorSpace space;
    bool wrap;
};

class VtkReference : public ::testing::TestWithParam<Case> {};

TEST_P(VtkReference, MatchesVtkColorTransferFunctionAtEverySample) {
    const Case c = GetParam();
    const auto ref = read_json(reference_dir() / (std::string(c.stem) + ".reference.json"));
    const auto preset_path = reference_dir() / ref["preset"].get<std::string>();
    const auto tf = TransferFunction::from_paraview_file(preset_path, 1);
    ASSERT_EQ(tf.interpolation().space, c.space) << color_space_name(tf.interpolation().space);
    ASSERT_EQ(tf.interpolation().hsv_wrap, c.wrap);

    std::vector<double> points;
    for (const auto& p : tf.colors()) points.push_back(p.x);
    std::size_t between = 0;
    for (const auto& s : ref["samples"]) {
        const double x = s[0].get<double>();
        const TfSample got = tf.evaluate(x);
        const double want[3] = {s[1].get<double>(), s[2].get<double>(), s[3].get<double>()};
        const float ours[3] = {got.r, got.g, got.b};
        const bool on_point = std::find(points.begin(), points.end(), x) != points.end();
        for (int i = 0; i < 3; ++i) {
            EXPECT_NEAR(ours[i], want[i], on_point ? round_trip : tolerance)
                << c.stem << " x = " << x << " channel " << i;
        }
        between += on_point ? 0 : 1;
    }
    EXPECT_GE(between, 60u) << "most samples must fall between the points";

    // Without NanColor ParaView keeps whatever NaN colour it had; we take the first point's.
    if (!read_json(preset_path)[0].contains("NanColor")) return;
    const TfSample nan = tf.evaluate(std::numeric_limits<double>::quiet_NaN());
    EXPECT_NEAR(nan.r, ref["nan"][0].get<double>(), tolerance);
    EXPECT_NEAR(nan.g, ref["nan"][1].get<double>(), tolerance);
    EXPECT_NEAR(nan.b, ref["nan"][2].get<double>(), tolerance);
}

INSTANTIATE_TEST_SUITE_P(
    ParaViewPresets, VtkReference,
    ::testing::Values(Case{"cool_to_warm", ColorSpace::diverging, false},
                      Case{"warm_to_cool", ColorSpace::diverging, false},
                      Case{"blue_orange_divergent", ColorSpace::lab, false},
                      Case{"cool_to_warm_extended", ColorSpace::lab, false},
                      Case{"viridis", ColorSpace::lab, false},
                      Case{"blue_green_orange", ColorSpace::lab, false},  // "CIELAB"
                      Case{"blue_to_red_rainbow", ColorSpace::hsv, false},
                      Case{"blue_to_red_rainbow_wrapped", ColorSpace::hsv, true},
                      Case{"blot", ColorSpace::hsv, false},
                      Case{"black_body_radiation", ColorSpace::rgb, false},
                      Case{"spectrum_step", ColorSpace::step, false}),
    [](const auto& info) { return std::string(info.param.stem); });

TEST(ColorSpaceShape, HsvWrapTakesTheOtherWayRoundTheHueCircle) {
    // Blue (hue 2/3) to red (hue 0): unwrapped through green, wrapped through magenta.
    const ColorInterpolation plain{ColorSpace::hsv, false, std::nullopt};
    const ColorInterpolation wrapped{ColorSpace::hsv, true, std::nullopt};
    const TransferFunction a("a", {{0, 0, 0, 1}, {1, 1, 0, 0}}, {{0, 1}}, 1, plain);
    const TransferFunction b("b", {{0, 0, 0, 1}, {1, 1, 0, 0}}, {{0, 1}}, 1, wrapped);
    EXPECT_FLOAT_EQ(a.evaluate(0.5).g, 1);  // hue 1/3: green
    EXPECT_FLOAT_EQ(b.evaluate(0.5).r, 1);  // hue 5/6: magenta
    EXPECT_FLOAT_EQ(b.evaluate(0.5).b, 1);
    EXPECT_FLOAT_EQ(b.evaluate(0.5).g, 0);
}

TEST(ColorSpaceShape, DivergingPassesThroughWhiteBetweenSaturatedEnds) {
    const TransferFunction tf("d", {{0, 0.23, 0.299, 0.754}, {1, 0.706, 0.016, 0.150}}, {{0, 1}}, 1,
                              {ColorSpace::diverging, false, std::nullopt});
    const TfSample mid = tf.evaluate(0.5);
    EXPECT_GT(mid.r, 0.85f);
    EXPECT_GT(mid.g, 0.85f);
    EXPECT_GT(mid.b, 0.85f);
    // RGB would give a dull purple there.
    const TransferFunction rgb("r", tf.colors(), tf.opacities(), 1);
    EXPECT_LT(rgb.evaluate(0.5).g, 0.2f);
}

TEST(ColorSpaceShape, StepTakesTheRightPointsColourOnEachSegment) {
    const TransferFunction tf("s", {{0, 1, 0, 0}, {1, 0, 1, 0}, {2, 0, 0, 1}}, {{0, 1}}, 1,
                              {ColorSpace::step, false, std::nullopt});
    EXPECT_EQ(tf.evaluate(0.01).g, 1);
    EXPECT_EQ(tf.evaluate(1).g, 1);
    EXPECT_EQ(tf.evaluate(1.01).b, 1);
    EXPECT_EQ(tf.evaluate(-1).r, 1);
}

TEST(ColorSpaceShape, RescalingKeepsTheColourSpace) {
    const auto tf =
        TransferFunction::from_paraview_file(reference_dir() / "presets" / "cool_to_warm.json", 1);
    const auto moved = tf.rescaled(0, 255);
    EXPECT_EQ(moved.interpolation(), tf.interpolation());
    const TfSample a = tf.evaluate(0.3), b = moved.evaluate(0.3 * 255);
    EXPECT_NEAR(a.r, b.r, 1e-6);
    EXPECT_NEAR(a.g, b.g, 1e-6);
    EXPECT_NEAR(a.b, b.b, 1e-6);
}

std::string error_of(const std::string& json) {
    test::TempDir dir;
    const auto path = dir / "preset.json";
    std::ofstream(path) << json;
    try {
        TransferFunction::from_paraview_file(path, 1);
    } catch (const common::FormatError& e) {
        return e.what();
    }
    return "no error";
}

TEST(ColorSpaceFile, UnknownColorSpaceNamesTheFileAndTheValue) {
    const std::string e = error_of(R"({"ColorSpace": "Wrapped", "RGBPoints": [0, 0, 0, 0]})");
    EXPECT_NE(e.find("preset.json"), std::string::npos) << e;
    EXPECT_NE(e.find("\"ColorSpace\""), std::string::npos) << e;
    EXPECT_NE(e.find("\"Wrapped\""), std::string::npos) << e;
    EXPECT_NE(error_of(R"({"ColorSpace": "Lab/CIEDE2000", "RGBPoints": [0, 0, 0, 0]})")
                  .find("not supported"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"ColorSpace": 3, "RGBPoints": [0, 0, 0, 0]})").find("not a string"),
              std::string::npos);
}

TEST(ColorSpaceFile, BadNanColorAndHsvWrapAreNamed) {
    EXPECT_NE(error_of(R"({"NanColor": [1, 2, 0], "RGBPoints": [0, 0, 0, 0]})").find("NanColor"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"NanColor": [1], "RGBPoints": [0, 0, 0, 0]})").find("NanColor"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"HSVWrap": 7, "RGBPoints": [0, 0, 0, 0]})").find("HSVWrap"),
              std::string::npos);
}

TEST(ColorSpaceFile, MissingColorSpaceIsRgbAndNanTakesTheFirstPointWithoutNanColor) {
    test::TempDir dir;
    const auto path = dir / "plain.json";
    std::ofstream(path) << R"({"RGBPoints": [0, 0.2, 0.4, 0.6, 1, 1, 1, 1]})";
    const auto tf = TransferFunction::from_paraview_file(path, 1);
    EXPECT_EQ(tf.interpolation().space, ColorSpace::rgb);
    EXPECT_FALSE(tf.interpolation().nan_color);
    EXPECT_FLOAT_EQ(tf.evaluate(std::nan("")).g, 0.4f);
}

}  // namespace
}  // namespace fovea::client
