// DICOM series (read_dicom_series): a series written from ch2 by Debian's DICOM tools, never
// by fovea, read back voxel for voxel and in world position against read_nifti of ch2.
//
// plastimatch writes the series (one CT slice a file, 16-bit signed, LPS positions); DCMTK's
// dcmodify edits tags (rescale, series, orientation); GDCM's gdcmconv recompresses. The
// files are renamed in a shuffled order, some without .dcm, so that neither the file name
// nor the writer's order can stand in for the position along the normal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <random>
#include <vector>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

constexpr const char* series_uid = "1.2.826.0.1.3680043.9.7433.1.1";

/// Runs a shell command; a failure (also a missing tool) fails the test, naming it.
void run(const std::string& command) {
    const std::string quiet = command + " >/dev/null 2>&1";
    ASSERT_EQ(std::system(quiet.c_str()), 0)
        << "failed: " << command
        << "\n(the DICOM tests need plastimatch, dcmtk and libgdcm-tools: scripts/setup-deps.sh)";
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

template <class F>
std::string format_error_of(F&& f) {
    try {
        f();
    } catch (const FormatError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no FormatError thrown";
    return "";
}

/// The files of a folder, sorted.
std::vector<fs::path> files_in(const fs::path& folder) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(folder)) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
}

/// ch2 written once as a DICOM series by plastimatch, with one known SeriesInstanceUID; the
/// files keep plastimatch's names (its slice order), and each test copies them shuffled.
class DicomSeries : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        s_dir = new TempDir;
        const auto ch2 = test::require_dataset("ch2.nii.gz");
        run("plastimatch convert --input " + quoted(ch2) + " --output-dicom " +
            quoted(s_dir->path() / "plain"));
        run("dcmodify -nb -i '(0020,000e)=" + std::string(series_uid) +
            "' -i '(0008,103e)=ch2 T1' " + quoted(s_dir->path() / "plain") + "/*");
        s_ch2 = new Volume(read_nifti(ch2));
    }
    static void TearDownTestSuite() {
        delete s_dir;
        delete s_ch2;
    }

    /// The series copied into `folder` under shuffled names (seeded), every other one
    /// without the .dcm extension. Returns the new paths in plastimatch's slice order.
    static std::vector<fs::path> shuffled_copy(const fs::path& folder, unsigned seed = 7) {
        fs::create_directories(folder);
        const auto source = files_in(s_dir->path() / "plain");
        std::vector<std::size_t> order(source.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::shuffle(order.begin(), order.end(), std::mt19937(seed));
        std::vector<fs::path> copies(source.size());
        for (std::size_t i = 0; i < source.size(); ++i) {
            const std::string name = "IM" + std::to_string(1000 + order[i]) + (i % 2 ? ".dcm" : "");
            copies[i] = folder / name;
            fs::copy_file(source[i], copies[i]);
        }
        return copies;
    }

    /// Voxel for voxel against ch2, each voxel mapped by `value` (the rescale).
    template <class F>
    static void expect_ch2(const Volume& v, F&& value) {
        expect_same(v, *s_ch2, value);
    }
    /// Voxel for voxel and in world position against `ch2` (ch2 or a re-placed copy).
    template <class F>
    static void expect_same(const Volume& v, const Volume& ch2, F&& value) {
        ASSERT_EQ(v.dims(), ch2.dims());
        std::int64_t wrong = 0;
        const auto& d = v.dims();
        for (std::int64_t z = 0; z < d[2]; ++z) {
            for (std::int64_t y = 0; y < d[1]; ++y) {
                for (std::int64_t x = 0; x < d[0]; ++x) {
                    if (v.value_at(x, y, z) != value(ch2.value_at(x, y, z))) ++wrong;
                }
            }
        }
        EXPECT_EQ(wrong, 0) << "voxels differing from ch2";
        // World positions: the corners and a few inner voxels, in mm.
        for (const Vec3 p : {Vec3{0, 0, 0}, Vec3{180, 0, 0}, Vec3{0, 216, 0}, Vec3{0, 0, 180},
                             Vec3{180, 216, 180}, Vec3{90, 108, 90}, Vec3{17, 201, 33}}) {
            const Vec3 a = v.affine().apply(p), b = ch2.affine().apply(p);
            for (int i = 0; i < 3; ++i) {
                EXPECT_NEAR(a[i], b[i], 1e-4)
                    << "world axis " << i << " of voxel " << p[0] << "," << p[1] << "," << p[2];
            }
        }
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(v.spacing()[i], ch2.spacing()[i], 1e-6);
    }

    static inline TempDir* s_dir = nullptr;
    static inline Volume* s_ch2 = nullptr;
};

TEST_F(DicomSeries, ReadsAShuffledSeriesAsCh2VoxelForVoxelAndInWorldPosition) {
    TempDir dir;
    shuffled_copy(dir / "ch2");
    const Volume v = load_volume((dir / "ch2").string());
    // 16-bit signed on disk, slope 1, values 0..254: kept an integer type.
    EXPECT_EQ(v.type(), ScalarType::i16);
    expect_ch2(v, [](double x) { return x; });
    EXPECT_TRUE(looks_like_volume_folder(dir / "ch2"));
    EXPECT_EQ(dataset_name(dir / "ch2"), "ch2");
}

TEST_F(DicomSeries, ReadsARotatedAnisotropicSeriesInWorldPosition) {
    // ch2 re-placed (x along -y at 0.8 mm, y along +x at 1.2 mm, 2 mm slices), so that the
    // two PixelSpacing values, the two direction cosines and their signs all differ.
    TempDir dir;
    Volume placed = *s_ch2;
    placed.set_spacing({0.8, 1.2, 2});
    placed.set_affine(Affine{{0, 1.2, 0, 100, -0.8, 0, 0, -120, 0, 0, 2, -70}});
    write_nifti(placed, dir / "placed.nii");
    run("plastimatch convert --input " + quoted(dir / "placed.nii") + " --output-dicom " +
        quoted(dir / "s"));
    const Volume v = read_dicom_series(dir / "s");
    expect_same(v, read_nifti(dir / "placed.nii"), [](double x) { return x; });
}

TEST_F(DicomSeries, AppliesAnIntegerRescaleAndKeepsAnIntegerType) {
    TempDir dir;
    shuffled_copy(dir / "s");
    run("dcmodify -nb -i '(0028,1053)=2' -i '(0028,1052)=-100' " + quoted(dir / "s") + "/*");
    const Volume v = read_dicom_series(dir / "s");
    EXPECT_EQ(v.type(), ScalarType::i16);
    expect_ch2(v, [](double x) { return 2 * x - 100; });
}

TEST_F(DicomSeries, AppliesAFractionalRescaleAsFloat) {
    TempDir dir;
    shuffled_copy(dir / "s");
    run("dcmodify -nb -i '(0028,1053)=0.5' -i '(0028,1052)=-3.25' " + quoted(dir / "s") + "/*");
    const Volume v = read_dicom_series(dir / "s");
    EXPECT_EQ(v.type(), ScalarType::f32);
    expect_ch2(v, [](double x) { return 0.5 * x - 3.25; });
}

TEST_F(DicomSeries, DecodesCompressedTransferSyntaxes) {
    TempDir dir;
    const auto files = shuffled_copy(dir / "s");
    // Lossless RLE, JPEG-LS and JPEG 2000 mixed with uncompressed slices in one series, as
    // an archive may hold them (every 6th slice: one gdcmconv run costs about 0.15 s).
    const char* codecs[] = {"--rle", "--jpegls", "--j2k"};
    for (std::size_t i = 0; i < files.size(); i += 6) {
        run(std::string("gdcmconv ") + codecs[(i / 6) % 3] + " " + quoted(files[i]) + " " +
            quoted(files[i]));
    }
    EXPECT_NE(test::slurp(files[0]).find("1.2.840.10008.1.2.5"), std::string::npos) << "not RLE";
    EXPECT_NE(test::slurp(files[6]).find("1.2.840.10008.1.2.4.80"), std::string::npos)
        << "not JPEG-LS lossless";
    EXPECT_NE(test::slurp(files[12]).find("1.2.840.10008.1.2.4.90"), std::string::npos)
        << "not JPEG 2000 lossless";
    expect_ch2(read_dicom_series(dir / "s"), [](double x) { return x; });
}

TEST_F(DicomSeries, RefusesTwoSeriesInOneFolderNamingEach) {
    TempDir dir;
    const auto files = shuffled_copy(dir / "s");
    run("dcmodify -nb -i '(0020,000e)=1.2.3.4' -i '(0008,103e)=scout' " + quoted(files[3]) + " " +
        quoted(files[50]) + " " + quoted(files[120]));
    const std::string e = format_error_of([&] { read_dicom_series(dir / "s"); });
    EXPECT_NE(e.find("2 DICOM series in one folder"), std::string::npos) << e;
    EXPECT_NE(e.find("1.2.3.4 'scout': 3 files"), std::string::npos) << e;
    EXPECT_NE(e.find(std::string(series_uid) + " 'ch2 T1': 178 files"), std::string::npos) << e;
}

TEST_F(DicomSeries, RefusesAMissingSliceNamingItsNeighbours) {
    TempDir dir;
    const auto files = shuffled_copy(dir / "s");
    fs::remove(files[90]);
    const std::string e = format_error_of([&] { read_dicom_series(dir / "s"); });
    EXPECT_NE(e.find("the gap between " + files[89].string() + " and " + files[91].string() +
                     " is 2 mm but the series' median gap is 1 mm"),
              std::string::npos)
        << e;
}

TEST_F(DicomSeries, RefusesASliceOffTheStack) {
    TempDir dir;
    const auto files = shuffled_copy(dir / "s");
    // Slice 100 moved 5 mm sideways: its position along the normal is unchanged.
    run("dcmodify -nb -i '(0020,0032)=95\\125\\29' " + quoted(files[100]));
    const std::string e = format_error_of([&] { read_dicom_series(dir / "s"); });
    EXPECT_NE(
        e.find(files[100].string() + " lies 5 mm off the line from the first slice to the last"),
        std::string::npos)
        << e;
}

TEST_F(DicomSeries, ReadsOneSliceAsAOneSliceVolume) {
    TempDir dir;
    const auto files = shuffled_copy(dir / "all");
    fs::create_directories(dir / "one");
    fs::copy_file(files[50], dir / "one" / "only");
    const Volume v = read_dicom_series(dir / "one");
    ASSERT_EQ(v.dims(), (Dims3{181, 217, 1}));
    EXPECT_EQ(v.value_at(90, 100, 0), s_ch2->value_at(90, 100, 50));
    EXPECT_EQ(v.affine().apply({3, 4, 0}), s_ch2->affine().apply({3, 4, 50}));
    EXPECT_EQ(v.affine().apply({0, 0, 1})[2] - v.affine().apply({0, 0, 0})[2], 1.0);
}

TEST_F(DicomSeries, RefusesADuplicatedSlice) {
    TempDir dir;
    const auto files = shuffled_copy(dir / "s");
    fs::copy_file(files[40], dir / "s" / "copy-of-40");
    const std::string e = format_error_of([&] { read_dicom_series(dir / "s"); });
    EXPECT_NE(e.find("lie at the same position along the slice normal"), std::string::npos) << e;
    EXPECT_NE(e.find("copy-of-40"), std::string::npos) << e;
    EXPECT_NE(e.find(files[40].string()), std::string::npos) << e;
}

TEST_F(DicomSeries, RefusesASliceOfAnotherSize) {
    TempDir dir;
    shuffled_copy(dir / "s");
    // A smaller volume, written by plastimatch too, whose one slice joins the series.
    Volume small({20, 30, 4}, ScalarType::u8);
    small.set_affine(s_ch2->affine());
    write_nifti(small, dir / "small.nii");
    run("plastimatch convert --input " + quoted(dir / "small.nii") + " --output-dicom " +
        quoted(dir / "small"));
    const auto small_files = files_in(dir / "small");
    run("dcmodify -nb -i '(0020,000e)=" + std::string(series_uid) + "' " + quoted(small_files[0]));
    fs::copy_file(small_files[0], dir / "s" / "zz-small");
    const std::string e = format_error_of([&] { read_dicom_series(dir / "s"); });
    EXPECT_NE(e.find("zz-small: Rows x Columns is 30 x 20 but "), std::string::npos) << e;
    EXPECT_NE(e.find(" has 217 x 181; every slice of a series must match"), std::string::npos) << e;
}

TEST_F(DicomSeries, RefusesADifferentOrientation) {
    TempDir dir;
    const auto files = shuffled_copy(dir / "s");
    run("dcmodify -nb -i '(0020,0037)=1\\0\\0\\0\\1\\0' " + quoted(files[10]));
    const std::string e = format_error_of([&] { read_dicom_series(dir / "s"); });
    EXPECT_NE(e.find("ImageOrientationPatient is 1\\0\\0\\0\\1\\0 but"), std::string::npos) << e;
}

TEST_F(DicomSeries, RefusesMultiFrameImages) {
    TempDir dir;
    const auto files = shuffled_copy(dir / "s");
    run("dcmodify -nb -i '(0028,0008)=2' " + quoted(files[5]));
    const std::string e = format_error_of([&] { read_dicom_series(dir / "s"); });
    EXPECT_NE(e.find(files[5].string() + ": NumberOfFrames (0028,0008) is 2: multi-frame"),
              std::string::npos)
        << e;
}

TEST_F(DicomSeries, RefusesColourImages) {
    TempDir dir;
    const auto files = shuffled_copy(dir / "s");
    run("dcmodify -nb -i '(0028,0002)=3' -i '(0028,0004)=RGB' " + quoted(files[7]));
    const std::string e = format_error_of([&] { read_dicom_series(dir / "s"); });
    EXPECT_NE(e.find(files[7].string() +
                     ": SamplesPerPixel (0028,0002) is 3 (RGB): colour images are not read"),
              std::string::npos)
        << e;
}

TEST_F(DicomSeries, RefusesAFolderWithNoDicomFile) {
    TempDir dir;
    std::ofstream(dir / "notes.txt")
        << "no DICOM here, though 132 bytes long: " << std::string(100, 'x');
    EXPECT_FALSE(holds_dicom_files(dir.path()));
    EXPECT_FALSE(looks_like_volume_folder(dir.path()));
    EXPECT_NE(format_error_of([&] {
                  read_dicom_series(dir.path());
              }).find(": no DICOM image files (none has \"DICM\" at byte 128)"),
              std::string::npos);
}

}  // namespace
}  // namespace fovea::common
