// The shared transfer-function flags: 3D Slicer's CT window presets, their exclusivity with
// --window/--level and --tf-range, and --labels.

#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "client/app/tf_range_options.hpp"
#include "common/util/errors.hpp"

namespace fovea::client {
namespace {

TEST(WindowPreset, SlicersNumbers) {
    // Slicer's Modules/Loadable/Volumes/Resources/VolumeDisplayPresets.json.
    EXPECT_EQ(window_preset_range("ct-brain"), (TfRange{0, 100}));       // W 100, L 50
    EXPECT_EQ(window_preset_range("ct-bone"), (TfRange{-100, 900}));     // W 1000, L 400
    EXPECT_EQ(window_preset_range("ct-lung"), (TfRange{-1200, 200}));    // W 1400, L -500
    EXPECT_EQ(window_preset_range("ct-abdomen"), (TfRange{-135, 215}));  // W 350, L 40
    EXPECT_EQ(window_presets().size(), 4u);
}

TEST(WindowPreset, AnUnknownNameListsTheKnownOnes) {
    try {
        window_preset_range("ct-liver");
        FAIL() << "no error";
    } catch (const common::UsageError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("'ct-liver'"), std::string::npos) << m;
        for (const char* n :
             {"ct-brain (W 100, L 50)", "ct-bone", "ct-lung (W 1400, L -500)", "ct-abdomen"}) {
            EXPECT_NE(m.find(n), std::string::npos) << m;
        }
    }
}

TEST(WindowPreset, ExcludesWindowLevelAndRangeInResolve) {
    TfRangeArgs a;
    a.window_preset = "ct-bone";
    EXPECT_EQ(a.resolve(), (TfRange{-100, 900}));
    a.window = 10;
    a.level = 5;
    EXPECT_THROW(a.resolve(), common::UsageError);
    a.window.reset();
    a.level.reset();
    a.tf_range = "0,1";
    EXPECT_THROW(a.resolve(), common::UsageError);
}

/// Parses `args` with the shared flags (and a --tf, as both front ends have); the exit code
/// CLI11 gives (0: parsed).
int parse(std::vector<std::string> args, TfRangeArgs& out, std::string* tf = nullptr) {
    CLI::App app("test");
    std::string tf_value = "mri-brain";
    app.add_option("--tf", tf_value, "transfer function");
    add_tf_range_options(app, out);
    std::vector<std::string> reversed(args.rbegin(), args.rend());
    try {
        app.parse(reversed);
    } catch (const CLI::ParseError& e) {
        return e.get_exit_code();
    }
    if (tf) *tf = tf_value;
    return 0;
}

TEST(WindowPreset, TheCommandLineRefusesItWithWindowLevelOrRange) {
    TfRangeArgs a;
    EXPECT_EQ(parse({"--window-preset", "ct-lung"}, a), 0);
    EXPECT_EQ(a.resolve(), (TfRange{-1200, 200}));
    TfRangeArgs b, c, d;
    EXPECT_NE(parse({"--window-preset", "ct-lung", "--window", "10", "--level", "0"}, b), 0);
    EXPECT_NE(parse({"--window-preset", "ct-lung", "--tf-range", "0,1"}, c), 0);
    EXPECT_EQ(parse({"--window", "10", "--level", "0"}, d), 0);  // still fine alone
}

TEST(WindowPreset, TheHelpListsTheNamesAndNumbers) {
    CLI::App app("test");
    TfRangeArgs a;
    add_tf_range_options(app, a);
    const std::string help = app.help();
    EXPECT_NE(help.find("ct-abdomen (W 350, L 40)"), std::string::npos) << help;
    EXPECT_NE(help.find("--labels"), std::string::npos) << help;
    EXPECT_NE(help.find("not yet resolved"), std::string::npos) << help;
}

TEST(LabelsOption, GivesTheLabelSpecAndExcludesTfAndRanges) {
    TfRangeArgs a;
    std::string tf;
    EXPECT_EQ(parse({"--labels", "distinct"}, a, &tf), 0);
    EXPECT_EQ(a.tf_spec(tf), "labels:distinct");
    EXPECT_FALSE(a.resolve());
    TfRangeArgs b, c, d;
    EXPECT_NE(parse({"--labels", "distinct", "--tf", "hot"}, b), 0);
    EXPECT_NE(parse({"--labels", "distinct", "--tf-range", "0,1"}, c), 0);
    EXPECT_NE(parse({"--labels", "distinct", "--window-preset", "ct-bone"}, d), 0);
    // Without --labels the spec is --tf's.
    TfRangeArgs e;
    EXPECT_EQ(e.tf_spec("hot"), "hot");
    // Set in code, not through the command line: tf_spec checks too.
    TfRangeArgs f;
    f.labels = "distinct";
    f.tf_range = "0,1";
    EXPECT_THROW(f.tf_spec("mri-brain"), common::UsageError);
}

}  // namespace
}  // namespace fovea::client
