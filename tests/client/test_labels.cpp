// Label volumes: FreeSurfer and ITK-SNAP label files, distinct colours, drawn by value.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <tuple>

#include "client/render/transfer_function.hpp"
#include "common/util/errors.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

std::filesystem::path labels_dir() { return test::test_data_dir() / "labels"; }

std::string format_error(const std::string& file) {
    try {
        LabelTable::from_file(labels_dir() / file);
    } catch (const common::FormatError& e) {
        return e.what();
    }
    return "no error";
}

float sigma_of(double alpha, double unit = 1) { return float(-std::log1p(-alpha) / unit); }

TEST(LabelFile, ReadsAFreeSurferColourTable) {
    const auto t = LabelTable::from_file(labels_dir() / "freesurfer_small.txt");
    EXPECT_EQ(t.kind(), "FreeSurfer colour table");
    ASSERT_EQ(t.entries().size(), 6u);
    const auto e = t.entry(3);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->name, "Left-Cerebral-Cortex");
    EXPECT_DOUBLE_EQ(e->r, 205 / 255.0);
    EXPECT_DOUBLE_EQ(e->g, 62 / 255.0);
    EXPECT_DOUBLE_EQ(e->b, 78 / 255.0);
    EXPECT_EQ(e->alpha, 1);  // A = 0: opaque
    EXPECT_DOUBLE_EQ(t.entry(41)->alpha, 1 - 128 / 255.0);
    EXPECT_FALSE(t.entry(5));
}

TEST(LabelFile, ReadsAnItkSnapLabelDescription) {
    const auto t = LabelTable::from_file(labels_dir() / "itksnap_small.txt");
    EXPECT_EQ(t.kind(), "ITK-SNAP label description");
    ASSERT_EQ(t.entries().size(), 4u);
    EXPECT_EQ(t.entry(1)->name, "Precentral L");
    EXPECT_EQ(t.entry(1)->r, 1);
    EXPECT_EQ(t.entry(2)->alpha, 0.5);
    EXPECT_EQ(t.entry(3)->name, "Hidden # not a comment");
    EXPECT_EQ(t.entry(3)->alpha, 0);  // VIS 0 hides it
}

TEST(LabelFile, MalformedLinesNameTheFileAndTheLine) {
    std::string e = format_error("bad_channel.txt");
    EXPECT_NE(e.find("bad_channel.txt:3:"), std::string::npos) << e;
    EXPECT_NE(e.find("B '300'"), std::string::npos) << e;
    e = format_error("duplicate.txt");
    EXPECT_NE(e.find("duplicate.txt:5:"), std::string::npos) << e;
    EXPECT_NE(e.find("line 2"), std::string::npos) << e;
    e = format_error("itksnap_short.txt");
    EXPECT_NE(e.find("itksnap_short.txt:2:"), std::string::npos) << e;
    EXPECT_NE(e.find("8 fields"), std::string::npos) << e;
    e = format_error("empty.txt");
    EXPECT_NE(e.find("empty.txt: no label lines"), std::string::npos) << e;
    e = format_error("no_such_file.txt");
    EXPECT_NE(e.find("cannot open"), std::string::npos) << e;
}

TEST(LabelFile, AFreeSurferLineWithAWrongFieldCountOrValueIsNamed) {
    test::TempDir dir;
    const auto path = dir / "lut.txt";
    std::ofstream(path) << "0 Unknown 0 0 0 0\n1 Name 1 2 3\nx Name 1 2 3 0\n";
    try {
        LabelTable::from_file(path);
        FAIL() << "no error";
    } catch (const common::FormatError& e) {
        EXPECT_NE(std::string(e.what()).find("lut.txt:2: expected 'value name R G B A'"),
                  std::string::npos)
            << e.what();
    }
    std::ofstream(path) << "0 Unknown 0 0 0 0\nx Name 1 2 3 0\n";
    try {
        LabelTable::from_file(path);
        FAIL() << "no error";
    } catch (const common::FormatError& e) {
        EXPECT_NE(std::string(e.what()).find("lut.txt:2: label value 'x'"), std::string::npos)
            << e.what();
    }
}

TEST(LabelTransferFunction, DrawsEachValueInItsLabelsColourNeverBlended) {
    const auto tf = TransferFunction::from_spec(
        "labels:" + (labels_dir() / "freesurfer_small.txt").string(), 0, 255, 2);
    ASSERT_TRUE(tf.labels());
    // Label 0 is transparent whatever the file says.
    EXPECT_EQ(tf.evaluate(0), TfSample{});
    const TfSample cortex{205 / 255.f, 62 / 255.f, 78 / 255.f, sigma_of(1 - 1e-6, 2)};
    EXPECT_EQ(tf.evaluate(3), cortex);
    // Between labels 3 and 4: the nearer one, not a blend.
    EXPECT_EQ(tf.evaluate(3.4), cortex);
    EXPECT_EQ(tf.evaluate(3.6), tf.evaluate(4));
    // No entry: grey, half opaque per unit.
    const TfSample unknown = tf.evaluate(5);
    EXPECT_EQ(unknown.r, 0.5f);
    EXPECT_EQ(unknown.g, 0.5f);
    EXPECT_FLOAT_EQ(unknown.sigma, sigma_of(LabelTable::unknown_alpha, 2));
    EXPECT_EQ(tf.evaluate(std::nan("")).r, 0.5f);
    EXPECT_EQ(tf.evaluate(1e300).r, 0.5f);
}

TEST(LabelTransferFunction, TheBakedTableHoldsOneEntryPerValueEvenForFloatData) {
    const auto tf = TransferFunction::from_spec("labels:distinct", 0, 1, 1);
    // Float-typed label data is baked with integer_values too (Player::bake_tf).
    const BakedTransferFunction baked(tf, 0, 200, true);
    ASSERT_EQ(baked.size(), 202u);  // 0 … 200 and the coarse super-voxels' grey
    for (int v = 0; v <= 200; ++v) {
        EXPECT_EQ(baked.lookup(v), tf.evaluate(v)) << v;
        EXPECT_EQ(baked.lookup(v + 0.49), baked.lookup(v)) << v;
    }
}

TEST(LabelTransferFunction, DistinctColoursDifferForNeighbouringValues) {
    const auto t = LabelTable::distinct();
    EXPECT_FALSE(t.entry(0));
    std::set<std::tuple<float, float, float>> seen;
    for (std::int64_t v = 1; v <= 200; ++v) {
        const TfSample s = t.sample(double(v), 1);
        EXPECT_TRUE((seen.insert({s.r, s.g, s.b}).second)) << v;
        const TfSample next = t.sample(double(v + 1), 1);
        // Neighbouring values (a coarse mean off by one) must not look alike.
        const double d = std::abs(s.r - next.r) + std::abs(s.g - next.g) + std::abs(s.b - next.b);
        EXPECT_GT(d, 0.2) << v;
    }
    // Deterministic: the same value, the same colour.
    EXPECT_EQ(t.sample(42, 1), LabelTable::distinct().sample(42, 1));
}

TEST(LabelTransferFunction, SpecErrors) {
    EXPECT_THROW(TransferFunction::from_spec("labels:", 0, 1, 1), common::UsageError);
    EXPECT_THROW(check_transfer_function_spec("labels:" + (labels_dir() / "empty.txt").string()),
                 common::FormatError);
    EXPECT_NO_THROW(check_transfer_function_spec("labels:distinct"));
}

}  // namespace
}  // namespace fovea::client
