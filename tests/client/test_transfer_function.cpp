// Transfer functions: presets, ParaView's opacity curve, ParaView preset files, baked tables
// (DESIGN.md §4, issue 4).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "client/render/transfer_function.hpp"
#include "common/util/errors.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

template <class Error>
std::string error_of(auto&& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "no error";
}

/// A function with one opacity segment from (0, 0) to (10, 1) with the given shape, and a
/// white colour, so opacity() shows the curve alone.
TransferFunction one_segment(double midpoint, double sharpness) {
    return TransferFunction("segment", {{0, 1, 1, 1}}, {{0, 0, midpoint, sharpness}, {10, 1}}, 1);
}

std::filesystem::path write_file(const test::TempDir& dir, const std::string& name,
                                 const std::string& text) {
    const auto path = dir / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

// ---------------------------------------------------------------------------------------------
// Presets

TEST(TransferFunction, EveryPresetNameLoads) {
    const auto names = TransferFunction::preset_names();
    for (const char* required : {"grayscale", "mri-brain", "ct-bone", "ct-soft-tissue"}) {
        EXPECT_NE(std::find(names.begin(), names.end(), required), names.end()) << required;
    }
    for (const auto& name : names) {
        const auto tf = TransferFunction::preset(name, 0, 255, 1);
        EXPECT_EQ(tf.name(), name);
        EXPECT_FALSE(tf.colors().empty()) << name;
        EXPECT_FALSE(tf.opacities().empty()) << name;
    }
}

TEST(TransferFunction, PresetsGiveNonNegativeSigmaAndColoursInTheUnitRange) {
    for (const auto& name : TransferFunction::preset_names()) {
        const double lo = -1024, hi = 3071;
        const auto tf = TransferFunction::preset(name, lo, hi, 0.5);
        for (int i = -100; i <= 1100; ++i) {
            const double v = lo + (hi - lo) * i / 1000.0;
            const TfSample s = tf.evaluate(v);
            ASSERT_GE(s.sigma, 0.f) << name << " at " << v;
            ASSERT_TRUE(std::isfinite(s.sigma)) << name << " at " << v;
            for (float c : {s.r, s.g, s.b}) {
                ASSERT_GE(c, 0.f) << name << " at " << v;
                ASSERT_LE(c, 1.f) << name << " at " << v;
            }
        }
    }
}

TEST(TransferFunction, PresetsStretchOverTheValueRange) {
    // The same normalised position gives the same sample whatever the range.
    for (const auto& name : TransferFunction::preset_names()) {
        const auto a = TransferFunction::preset(name, 0, 1, 1);
        const auto b = TransferFunction::preset(name, 100, 300, 1);
        for (double t : {0.0, 0.05, 0.2, 0.45, 0.65, 0.9, 1.0}) {
            const TfSample sa = a.evaluate(t);
            const TfSample sb = b.evaluate(100 + 200 * t);
            EXPECT_NEAR(sa.r, sb.r, 1e-6) << name << " at " << t;
            EXPECT_NEAR(sa.sigma, sb.sigma, 1e-6) << name << " at " << t;
        }
    }
}

TEST(TransferFunction, PresetOpacitiesStayModestForSoftStructures) {
    // A 200-voxel-deep MRI must stay translucent: soft tissue α per unit at most 0.1.
    EXPECT_LE(TransferFunction::preset("grayscale", 0, 1, 1).opacity(1.0), 0.1);
    const auto mri = TransferFunction::preset("mri-brain", 0, 1, 1);
    for (double t = 0; t <= 1.0; t += 0.01) EXPECT_LE(mri.opacity(t), 0.1) << t;
}

TEST(TransferFunction, MriBrainBackgroundBelowTenPercentIsTransparent) {
    const auto tf = TransferFunction::preset("mri-brain", 0, 1000, 1);
    for (double v = 0; v <= 100; v += 5) EXPECT_EQ(tf.evaluate(v).sigma, 0.f) << v;
    EXPECT_GT(tf.evaluate(400).sigma, 0.f);
    // White matter is denser and lighter than soft tissue.
    EXPECT_GT(tf.evaluate(800).sigma, tf.evaluate(400).sigma);
    EXPECT_GT(tf.evaluate(800).b, tf.evaluate(400).b);
}

TEST(TransferFunction, CtBoneIsTransparentBelowSixtyPercentAndOpaqueAbove) {
    const auto tf = TransferFunction::preset("ct-bone", -1000, 3000, 1);
    for (double v = -1000; v <= 1400; v += 100) EXPECT_EQ(tf.evaluate(v).sigma, 0.f) << v;
    EXPECT_GE(tf.opacity(3000), 0.5);
    EXPECT_GT(tf.evaluate(2500).r, 0.9f);
}

TEST(TransferFunction, CtSoftTissueIsReddishAndTranslucentBetweenThirtyAndFiftyPercent) {
    const auto tf = TransferFunction::preset("ct-soft-tissue", 0, 100, 1);
    for (double v : {32.0, 40.0, 48.0}) {
        const TfSample s = tf.evaluate(v);
        EXPECT_GT(s.r, s.g) << v;
        EXPECT_GT(s.r, s.b) << v;
        EXPECT_GT(tf.opacity(v), 0) << v;
        EXPECT_LE(tf.opacity(v), 0.1) << v;
    }
    EXPECT_GT(tf.opacity(90), tf.opacity(45));
}

TEST(TransferFunction, UnknownPresetErrorListsTheKnownNames) {
    const auto message =
        error_of<common::UsageError>([] { TransferFunction::preset("rainbow", 0, 1, 1); });
    EXPECT_NE(message.find("'rainbow'"), std::string::npos) << message;
    for (const auto& name : TransferFunction::preset_names()) {
        EXPECT_NE(message.find(name), std::string::npos) << message;
    }
}

TEST(TransferFunction, RefusesAnEmptyOrReversedPresetRange) {
    EXPECT_NE(error_of<common::UsageError>([] { TransferFunction::preset("hot", 2, 1, 1); }),
              "no error");
    EXPECT_NE(
        error_of<common::UsageError>([] { TransferFunction::preset("hot", 0, std::nan(""), 1); }),
        "no error");
}

// ---------------------------------------------------------------------------------------------
// σ

TEST(TransferFunction, SigmaIsMinusLogOfOneMinusAlphaOverTheOpacityUnit) {
    for (double u : {0.25, 1.0, 2.0}) {
        const TransferFunction tf("c", {{0, 0, 0, 0}}, {{0, 0.3}}, u);
        EXPECT_FLOAT_EQ(tf.evaluate(0).sigma, static_cast<float>(-std::log(0.7) / u)) << u;
    }
    // α = 1 is clamped to 1 − 1e-6: large but finite.
    const TransferFunction opaque("o", {{0, 0, 0, 0}}, {{0, 1}}, 2);
    EXPECT_FLOAT_EQ(opaque.evaluate(0).sigma, static_cast<float>(-std::log(1e-6) / 2));
    const TransferFunction clear("z", {{0, 0, 0, 0}}, {{0, 0}}, 2);
    EXPECT_EQ(clear.evaluate(0).sigma, 0.f);
}

TEST(TransferFunction, RefusesANonPositiveOpacityUnit) {
    for (double u : {0.0, -1.0, std::nan("")}) {
        const auto message =
            error_of<common::UsageError>([&] { TransferFunction::preset("grayscale", 0, 1, u); });
        EXPECT_NE(message.find("opacity unit"), std::string::npos) << message;
    }
}

// ---------------------------------------------------------------------------------------------
// The opacity curve, as vtkPiecewiseFunction

TEST(TransferFunction, MidpointHalfAndSharpnessZeroIsLinear) {
    const auto tf = one_segment(0.5, 0);
    for (double x = 0; x <= 10; x += 0.5) EXPECT_DOUBLE_EQ(tf.opacity(x), x / 10) << x;
}

TEST(TransferFunction, SharpnessOneIsAStepAtTheMidpoint) {
    const auto tf = one_segment(0.3, 1);
    EXPECT_EQ(tf.opacity(1), 0);
    EXPECT_EQ(tf.opacity(2.99), 0);
    EXPECT_EQ(tf.opacity(3.0), 1);
    EXPECT_EQ(tf.opacity(7), 1);
}

TEST(TransferFunction, MidpointQuarterGivesHalfAlphaAtAQuarterOfTheInterval) {
    const auto tf = one_segment(0.25, 0);
    EXPECT_DOUBLE_EQ(tf.opacity(2.5), 0.5);
    // Linear on each side of the midpoint.
    EXPECT_DOUBLE_EQ(tf.opacity(1.25), 0.25);
    EXPECT_DOUBLE_EQ(tf.opacity(6.25), 0.75);
}

TEST(TransferFunction, HermiteWithSharpnessHalfIsMonotoneAndHalfwayAtTheMidpoint) {
    const auto tf = one_segment(0.4, 0.5);
    EXPECT_NEAR(tf.opacity(4), 0.5, 1e-12);
    double previous = tf.opacity(0);
    EXPECT_EQ(previous, 0);
    for (int i = 1; i <= 1000; ++i) {
        const double a = tf.opacity(i / 100.0);
        EXPECT_GE(a, previous) << i / 100.0;
        EXPECT_LE(a, 1) << i / 100.0;
        previous = a;
    }
    EXPECT_EQ(previous, 1);
    // Sharper than linear: below the midpoint the curve lies under the line.
    EXPECT_LT(tf.opacity(1), 0.5 * 1 / 4);
}

TEST(TransferFunction, MidpointAtTheEndsOfTheIntervalStaysFinite) {
    for (double m : {0.0, 1.0}) {
        for (double sharpness : {0.0, 0.5, 1.0}) {
            const auto tf = one_segment(m, sharpness);
            for (double x = 0; x <= 10; x += 0.25) {
                const double a = tf.opacity(x);
                EXPECT_TRUE(a >= 0 && a <= 1) << m << " " << sharpness << " " << x << " " << a;
            }
        }
    }
}

TEST(TransferFunction, ValuesOutsideThePointsClampToTheEnds) {
    const TransferFunction tf("c", {{10, 0.2, 0.3, 0.4}, {20, 0.6, 0.7, 0.8}},
                              {{10, 0.1}, {20, 0.9}}, 1);
    EXPECT_EQ(tf.opacity(-1e9), 0.1);
    EXPECT_EQ(tf.opacity(1e9), 0.9);
    EXPECT_EQ(tf.evaluate(0).r, 0.2f);
    EXPECT_EQ(tf.evaluate(25).b, 0.8f);
}

TEST(TransferFunction, ColourIsLinearInRgbBetweenPoints) {
    const TransferFunction tf("c", {{0, 0, 1, 0.5}, {4, 1, 0, 0.5}}, {{0, 0}}, 1);
    const TfSample s = tf.evaluate(1);
    EXPECT_FLOAT_EQ(s.r, 0.25f);
    EXPECT_FLOAT_EQ(s.g, 0.75f);
    EXPECT_FLOAT_EQ(s.b, 0.5f);
}

TEST(TransferFunction, AStepInTheColourPointsTakesTheLeftColourAtTheStep) {
    const TransferFunction tf("c", {{0, 0, 0, 0}, {5, 0, 0, 0}, {5, 1, 1, 1}, {10, 1, 1, 1}},
                              {{0, 0}}, 1);
    EXPECT_EQ(tf.evaluate(5).r, 0.f);
    EXPECT_EQ(tf.evaluate(5.0001).r, 1.f);
}

// ---------------------------------------------------------------------------------------------
// ParaView preset files

// ParaView's "Cool to Warm" colour map as its preset file writes it, with an opacity curve
// added (and keys fovea ignores).
constexpr const char* cool_to_warm = R"([
  {
    "ColorSpace" : "Diverging",
    "Creator" : "Kenneth Moreland",
    "DefaultMap" : true,
    "Name" : "Cool to Warm",
    "NanColor" : [1, 1, 0],
    "Points" : [-100, 0, 0.5, 0, 0, 0.2, 0.25, 0.5, 100, 1, 0.5, 0],
    "RGBPoints" :
    [
      -100, 0.23137254902, 0.298039215686, 0.752941176471,
      0, 0.865, 0.865, 0.865,
      100, 0.705882352941, 0.0156862745098, 0.149019607843
    ]
  },
  { "Name" : "ignored", "RGBPoints" : [0, 0, 0, 0] }
])";

TEST(ParaViewPreset, CoolToWarmLoadsWithExactValuesAtTheControlPoints) {
    test::TempDir dir;
    const auto path = write_file(dir, "cool_to_warm.json", cool_to_warm);
    const auto tf = TransferFunction::from_paraview_file(path, 0.5);
    EXPECT_EQ(tf.name(), "Cool to Warm");
    EXPECT_EQ(tf.opacity_unit(), 0.5);
    ASSERT_EQ(tf.colors().size(), 3u);
    ASSERT_EQ(tf.opacities().size(), 3u);
    EXPECT_EQ(tf.opacities()[1].midpoint, 0.25);
    EXPECT_EQ(tf.opacities()[1].sharpness, 0.5);

    const TfSample a = tf.evaluate(-100);
    EXPECT_EQ(a.r, static_cast<float>(0.23137254902));
    EXPECT_EQ(a.g, static_cast<float>(0.298039215686));
    EXPECT_EQ(a.b, static_cast<float>(0.752941176471));
    EXPECT_EQ(a.sigma, 0.f);
    const TfSample b = tf.evaluate(0);
    EXPECT_EQ(b.r, 0.865f);
    EXPECT_FLOAT_EQ(b.sigma, static_cast<float>(-std::log(1 - 0.2) / 0.5));
    const TfSample c = tf.evaluate(100);
    EXPECT_EQ(c.g, static_cast<float>(0.0156862745098));
    EXPECT_FLOAT_EQ(c.sigma, static_cast<float>(-std::log(1e-6) / 0.5));
    // Linear opacity in the first segment, halfway at the middle.
    EXPECT_DOUBLE_EQ(tf.opacity(-50), 0.1);
}

TEST(ParaViewPreset, ASingleObjectWithoutPointsGetsAnOpacityRampOverTheColourRange) {
    test::TempDir dir;
    const auto path = write_file(dir, "ramp.json", R"({"RGBPoints": [10, 0, 0, 0, 30, 1, 1, 1]})");
    const auto tf = TransferFunction::from_paraview_file(path, 1);
    EXPECT_EQ(tf.name(), "ramp");
    EXPECT_EQ(tf.opacity(10), 0);
    EXPECT_DOUBLE_EQ(tf.opacity(20), 0.5);
    EXPECT_EQ(tf.opacity(30), 1);
}

TEST(ParaViewPreset, FromSpecRescalesOntoTheDataRangeAsParaViewDoes) {
    // Cool to Warm spans −100..100 in the file; applied to data 0..255 (ParaView's default
    // when a preset is applied) its middle point lands on 127.5, its ends on 0 and 255.
    test::TempDir dir;
    const auto path = write_file(dir, "cool_to_warm.json", cool_to_warm);
    const auto raw = TransferFunction::from_paraview_file(path, 1);
    const auto on_data = TransferFunction::from_spec(path.string(), 0, 255, 1);
    EXPECT_EQ(on_data.colors().front().x, 0);
    EXPECT_EQ(on_data.colors()[1].x, 127.5);
    EXPECT_EQ(on_data.colors().back().x, 255);
    for (double t : {0.0, 0.1, 0.37, 0.5, 0.9, 1.0}) {
        const TfSample a = raw.evaluate(-100 + 200 * t), b = on_data.evaluate(255 * t);
        EXPECT_NEAR(a.r, b.r, 1e-6) << t;
        EXPECT_NEAR(a.g, b.g, 1e-6) << t;
        EXPECT_NEAR(a.b, b.b, 1e-6) << t;
        EXPECT_NEAR(raw.opacity(-100 + 200 * t), on_data.opacity(255 * t), 1e-12) << t;
    }
    // An explicit range wins over the data's; rescaling to the file's own range is the identity.
    const auto fixed = TransferFunction::from_spec(path.string(), 0, 255, 1, TfRange{-100, 100});
    EXPECT_EQ(fixed.colors()[1].x, 0);
    EXPECT_EQ(fixed.opacities()[1].x, raw.opacities()[1].x);
}

TEST(WindowLevel, IsTheRangeAPresetSpans) {
    EXPECT_EQ(window_level_range(400, 40), (TfRange{-160, 240}));
    const auto tf = TransferFunction::from_spec("grayscale", 0, 255, 1, window_level_range(100, 50));
    EXPECT_EQ(tf.evaluate(0), tf.evaluate(-5));     // below the window: the first point's
    EXPECT_EQ(tf.evaluate(100), tf.evaluate(255));  // above: the last's
    EXPECT_NE(tf.evaluate(25), tf.evaluate(75));
    const auto same = TransferFunction::from_spec("grayscale", 0, 255, 1, TfRange{0, 100});
    for (double v : {0.0, 10.0, 50.0, 99.0, 200.0}) EXPECT_EQ(tf.evaluate(v), same.evaluate(v));

    EXPECT_EQ(error_of<common::UsageError>([] { window_level_range(0, 40); }),
              "--window 0: expected a width > 0");
    EXPECT_EQ(error_of<common::UsageError>([] { window_level_range(10, INFINITY); }),
              "--level inf: expected a finite value");
    EXPECT_EQ(parse_tf_range("-1000,3000.5", "--tf-range"), (TfRange{-1000, 3000.5}));
    EXPECT_EQ(error_of<common::UsageError>([] { parse_tf_range("5,5", "--tf-range"); }),
              "--tf-range '5,5': LO must be below HI");
    EXPECT_EQ(error_of<common::UsageError>([] { parse_tf_range("5", "--tf-range"); }),
              "--tf-range '5': expected LO,HI (two finite numbers)");
    EXPECT_EQ(error_of<common::UsageError>([] { tf_range_from_options(100.0, {}, ""); }),
              "--window and --level go together (the width and centre of the range the "
              "transfer function spans)");
    EXPECT_EQ(error_of<common::UsageError>([] { tf_range_from_options(100.0, 50.0, "0,1"); }),
              "--tf-range and --window/--level both set the range: give one");
    EXPECT_EQ(tf_range_from_options({}, {}, ""), std::nullopt);
}

TEST(ParaViewPreset, BadFilesNameTheFileAndTheKey) {
    struct Case {
        const char* text;
        const char* message;
    };
    const Case cases[] = {
        {R"([{"Name": "x"}])", R"("RGBPoints" is missing)"},
        {R"({"RGBPoints": 3})", R"("RGBPoints" must be an array of numbers)"},
        {R"({"RGBPoints": [0, 0, 0, 0, 1, 1, 1]})",
         R"("RGBPoints" has 7 numbers, not a multiple of 4)"},
        {R"({"RGBPoints": [0, 0, "a", 0]})", R"("RGBPoints" element 2 is not a number)"},
        {R"({"RGBPoints": []})", R"("RGBPoints" has no points)"},
        {R"({"RGBPoints": [1, 0, 0, 0, 0, 1, 1, 1]})",
         R"("RGBPoints" point 1: x = 0 is less than the previous x = 1)"},
        {R"({"RGBPoints": [0, 0, 1.5, 0]})", R"("RGBPoints" point 0: g = 1.5 is outside [0, 1])"},
        {R"({"RGBPoints": [0, 0, 0, -0.5]})", R"("RGBPoints" point 0: b = -0.5 is outside)"},
        {R"({"RGBPoints": [0, 0, 0, 0], "Points": [0, 0, 0.5]})",
         R"("Points" has 3 numbers, not a multiple of 4)"},
        {R"({"RGBPoints": [0, 0, 0, 0], "Points": []})", R"("Points" has no points)"},
        {R"({"RGBPoints": [0, 0, 0, 0], "Points": [0, null, 0.5, 0]})",
         R"("Points" element 1 is not a number)"},
        {R"({"RGBPoints": [0, 0, 0, 0], "Points": [0, 1.2, 0.5, 0]})",
         R"("Points" point 0: alpha = 1.2 is outside [0, 1])"},
        {R"({"RGBPoints": [0, 0, 0, 0], "Points": [0, 0, 0.5, 0, 1, 0.5, -0.1, 0]})",
         R"("Points" point 1: midpoint = -0.1 is outside [0, 1])"},
        {R"({"RGBPoints": [0, 0, 0, 0], "Points": [0, 0.5, 0.5, 2]})",
         R"("Points" point 0: sharpness = 2 is outside [0, 1])"},
        {R"({"RGBPoints": [0, 0, 0, 0], "Points": [5, 0, 0.5, 0, 4, 1, 0.5, 0]})",
         R"("Points" point 1: x = 4 is less than the previous x = 5)"},
        {R"({"RGBPoints": [0, 0, 0, 0], "Name": 7})", R"("Name" is not a string)"},
        {R"({"RGBPoints": [0, 0, )", "is not valid JSON: [json.exception.parse_error"},
        {R"([])", "is an empty list of presets"},
        {R"([3])", "the first element of the list is not a preset object"},
        {R"(42)", "expected a ParaView preset object or a list of them"},
    };
    test::TempDir dir;
    int n = 0;
    for (const auto& c : cases) {
        const auto path = write_file(dir, "bad" + std::to_string(n++) + ".json", c.text);
        const auto message =
            error_of<common::FormatError>([&] { TransferFunction::from_paraview_file(path, 1); });
        EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << c.text << " → " << message;
        EXPECT_NE(message.find(c.message), std::string::npos) << c.text << " → " << message;
    }
}

TEST(ParaViewPreset, AnUnreadableFileNamesTheFile) {
    test::TempDir dir;
    const auto path = dir / "missing.json";
    const auto message =
        error_of<common::FormatError>([&] { TransferFunction::from_paraview_file(path, 1); });
    EXPECT_EQ(message, path.string() + ": cannot open the transfer function file");
}

TEST(ParaViewPreset, FromSpecTakesAPresetNameOrAJsonPath) {
    EXPECT_EQ(TransferFunction::from_spec("ct-bone", 0, 1, 1).name(), "ct-bone");
    test::TempDir dir;
    const auto path = write_file(dir, "ctw.JSON", cool_to_warm);
    EXPECT_EQ(TransferFunction::from_spec(path.string(), 0, 1, 1).name(), "Cool to Warm");

    const auto message =
        error_of<common::UsageError>([] { TransferFunction::from_spec("bone.txt", 0, 1, 1); });
    EXPECT_NE(message.find("'bone.txt'"), std::string::npos) << message;
    for (const auto& name : TransferFunction::preset_names()) {
        EXPECT_NE(message.find(name), std::string::npos) << message;
    }
}

// ---------------------------------------------------------------------------------------------
// Baked tables

TEST(BakedTransferFunction, IntegerTableIsExactAtEachIntegerAndClampedOutside) {
    const auto tf = TransferFunction::preset("mri-brain", -20, 235, 1);
    const BakedTransferFunction baked(tf, -20, 235, true);
    ASSERT_EQ(baked.size(), 256u);
    for (int v = -20; v <= 235; ++v) {
        EXPECT_EQ(baked.lookup(v), tf.evaluate(v)) << v;
        // Integer data never holds anything else, but a value read through a float rounds.
        EXPECT_EQ(baked.lookup(v + 0.4), tf.evaluate(v)) << v;
        EXPECT_EQ(baked.lookup(v - 0.4), tf.evaluate(v)) << v;
    }
    EXPECT_EQ(baked.lookup(-21), tf.evaluate(-20));
    EXPECT_EQ(baked.lookup(-1e30), tf.evaluate(-20));
    EXPECT_EQ(baked.lookup(236), tf.evaluate(235));
    EXPECT_EQ(baked.lookup(1e30), tf.evaluate(235));
}

TEST(BakedTransferFunction, FloatBinsAreTheNearestBinCentre) {
    const auto tf = TransferFunction::preset("hot", -1, 1, 1);
    const int bins = 5;  // centres at -1, -0.5, 0, 0.5, 1
    const BakedTransferFunction baked(tf, -1, 1, false, bins);
    ASSERT_EQ(baked.size(), 5u);
    for (int i = 0; i < bins; ++i) {
        const double centre = -1 + 0.5 * i;
        EXPECT_EQ(baked.lookup(centre), tf.evaluate(centre)) << centre;
        EXPECT_EQ(baked.lookup(centre + 0.24), tf.evaluate(centre)) << centre;
        EXPECT_EQ(baked.lookup(centre - 0.24), tf.evaluate(centre)) << centre;
    }
    EXPECT_EQ(baked.lookup(-0.26), tf.evaluate(-0.5));
    EXPECT_EQ(baked.lookup(-5), tf.evaluate(-1));
    EXPECT_EQ(baked.lookup(5), tf.evaluate(1));
}

TEST(BakedTransferFunction, ADegenerateRangeGivesOneEntry) {
    const auto tf = TransferFunction::preset("grayscale", 0, 10, 1);
    for (bool integer : {true, false}) {
        const BakedTransferFunction baked(tf, 7, 7, integer);
        ASSERT_EQ(baked.size(), 1u) << integer;
        EXPECT_EQ(baked.lookup(7), tf.evaluate(7)) << integer;
        EXPECT_EQ(baked.lookup(-3), tf.evaluate(7)) << integer;
        EXPECT_EQ(baked.lookup(99), tf.evaluate(7)) << integer;
    }
}

TEST(BakedTransferFunction, NanAndInfinitiesLookUpTheEndEntries) {
    const auto tf = TransferFunction::preset("grayscale", 0, 255, 1);
    const double inf = std::numeric_limits<double>::infinity();
    for (bool integer : {true, false}) {
        const BakedTransferFunction baked(tf, 0, 255, integer);
        EXPECT_EQ(baked.lookup(std::nan("")), tf.evaluate(0)) << integer;
        EXPECT_EQ(baked.lookup(-inf), tf.evaluate(0)) << integer;
        EXPECT_EQ(baked.lookup(inf), tf.evaluate(255)) << integer;
    }
}

TEST(BakedTransferFunction, RefusesATableOverTheCap) {
    const auto tf = TransferFunction::preset("grayscale", 0, 1, 1);
    // 32-bit integers span 2^32 values: more than a table should hold.
    const auto message = error_of<common::UsageError>(
        [&] { BakedTransferFunction(tf, -2147483648.0, 2147483647.0, true); });
    EXPECT_NE(message.find("table entries"), std::string::npos) << message;
    EXPECT_NO_THROW(BakedTransferFunction(tf, 0, (1 << 20) - 1, true));
    EXPECT_NE(error_of<common::UsageError>([&] { BakedTransferFunction(tf, 0, 1, false, 1); }),
              "no error");
    EXPECT_NE(error_of<common::UsageError>([&] { BakedTransferFunction(tf, 1, 0, true); }),
              "no error");
}

}  // namespace
}  // namespace fovea::client
