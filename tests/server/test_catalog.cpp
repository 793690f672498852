// The catalog: what a data folder offers, and which names a client may send.

#include <gtest/gtest.h>

#include <fstream>

#include "common/util/errors.hpp"
#include "server/catalog.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::server {
namespace {

TEST(Catalog, ScansTheFetchedDataSetsByName) {
    test::require_dataset("ch2.nii.gz");
    const Catalog c = Catalog::scan(test::datasets_dir());
    ASSERT_NE(c.find("ch2"), nullptr);
    EXPECT_EQ(c.find("ch2")->source, (test::datasets_dir() / "ch2.nii.gz").string());
    ASSERT_NE(c.find("brainsmall"), nullptr);
    ASSERT_NE(c.find("counties-10m"), nullptr);
    EXPECT_EQ(c.find("counties-10m")->kind, proto::DatasetKind::map);
    EXPECT_EQ(c.find("ch2")->kind, proto::DatasetKind::volume);
    EXPECT_EQ(c.find("ch2.nii.gz"), nullptr);
}

TEST(Catalog, IgnoresOtherFilesAndWarnsAboutDuplicateNames) {
    test::TempDir dir;
    std::ofstream(dir / "a.nrrd") << "x";
    std::ofstream(dir / "a.nii") << "x";
    std::ofstream(dir / "readme.txt") << "x";
    std::filesystem::create_directories(dir / "empty-folder");
    const Catalog c = Catalog::scan(dir.path());
    ASSERT_EQ(c.entries().size(), 1u);
    EXPECT_EQ(c.entries()[0].name, "a");
    EXPECT_EQ(c.entries()[0].source, (dir / "a.nii").string()) << "first in sorted order";
    ASSERT_EQ(c.warnings().size(), 1u);
    EXPECT_NE(c.warnings()[0].find("already taken"), std::string::npos);
}

TEST(Catalog, ListsDicomFoldersImageStacksAndMetaImagesOnce) {
    test::TempDir dir;
    // Found by content: a DICOM file is "DICM" at byte 128, whatever its name.
    std::filesystem::create_directories(dir / "ct-head");
    std::ofstream(dir / "ct-head" / "IM0001") << std::string(128, '\0') << "DICM"
                                              << "rest";
    std::filesystem::create_directories(dir / "slices");
    std::ofstream(dir / "slices" / "s01.PNG") << "x";
    std::ofstream(dir / "slices" / "volume.json") << "{}";
    // head.raw is head.mhd's data, not a second data set.
    std::ofstream(dir / "head.mhd") << "x";
    std::ofstream(dir / "head.raw") << "x";
    std::ofstream(dir / "scan.mha") << "x";
    const Catalog c = Catalog::scan(dir.path());
    std::vector<std::string> names;
    for (const auto& e : c.entries()) names.push_back(e.name);
    EXPECT_EQ(names, (std::vector<std::string>{"ct-head", "head", "scan", "slices"}));
    EXPECT_TRUE(c.warnings().empty()) << c.warnings()[0];
    EXPECT_EQ(c.find("head")->source, (dir / "head.mhd").string());
}

TEST(Catalog, ClosestNamesAreWhatDidYouMeanOffers) {
    const std::vector<std::string> names = {"ch2", "ch2bet", "ch2better", "aal", "brodmann"};
    EXPECT_EQ(closest_names("ch3", names), (std::vector<std::string>{"ch2"}));
    EXPECT_EQ(closest_names("ch2bte", names), (std::vector<std::string>{"ch2bet"}));
    EXPECT_EQ(closest_names("ch2bettr", names), (std::vector<std::string>{"ch2better", "ch2bet"}));
    EXPECT_EQ(closest_names("brodman", names), (std::vector<std::string>{"brodmann"}));
    EXPECT_TRUE(closest_names("zzzzzz", names).empty());
    EXPECT_EQ(closest_names("ch", names, 1), (std::vector<std::string>{"ch2"}));
}

TEST(Catalog, RefusesAMissingFolder) {
    EXPECT_THROW(Catalog::scan("/nonexistent/folder"), common::FormatError);
}

TEST(Catalog, ServesThePhantomsWithoutAFolder) {
    const Catalog c = Catalog::phantoms();
    ASSERT_NE(c.find("shepp-logan"), nullptr);
    EXPECT_EQ(c.find("shepp-logan")->source, "phantom:shepp-logan:256");
    ASSERT_NE(c.find("marschner-lobb"), nullptr);
}

TEST(Catalog, NamesWithPathsOrDotsAreInvalid) {
    EXPECT_FALSE(invalid_name_reason("ch2"));
    EXPECT_FALSE(invalid_name_reason("HarvardOxford-cort-maxprob-thr0-1mm"));
    EXPECT_EQ(invalid_name_reason("../ch2"), "the name contains a path separator");
    EXPECT_EQ(invalid_name_reason(".."), "the name contains '..'");
    EXPECT_EQ(invalid_name_reason("a\\b"), "the name contains a path separator");
    EXPECT_EQ(invalid_name_reason(""), "the name is empty");
    EXPECT_EQ(invalid_name_reason(std::string("a\0b", 3)),
              "the name contains a non-printable byte");
    EXPECT_EQ(invalid_name_reason(std::string(300, 'a')), "the name is longer than 255 bytes");
}

}  // namespace
}  // namespace fovea::server
