// MetaImage (read_metaimage): ch2 written as .mha and .mhd by plastimatch (ITK's MetaIO
// writer, from Debian), read back voxel for voxel and in world position against read_nifti.
//
// plastimatch writes MET_UCHAR, MET_SHORT, MET_FLOAT and MET_UINT but neither MET_USHORT,
// MET_CHAR, big-endian nor compressed data, so those cases take plastimatch's header with
// the data rewritten here (byte-swapped, narrowed or zlib-compressed through zlib itself);
// the malformed headers are written by hand.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdlib>
#include <fstream>
#include <vector>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

void run(const std::string& command) {
    const std::string quiet = command + " >/dev/null 2>&1";
    ASSERT_EQ(std::system(quiet.c_str()), 0)
        << "failed: " << command << "\n(the MetaImage tests need plastimatch: "
        << "scripts/setup-deps.sh)";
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

void write_bytes(const fs::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
}

/// Replaces the line starting with `key` (plastimatch's "Key = ..." lines) by `line`.
std::string replace_line(std::string header, const std::string& key, const std::string& line) {
    const auto at = header.find(key + " =");
    EXPECT_NE(at, std::string::npos) << key;
    const auto end = header.find('\n', at);
    return header.replace(at, end - at, line);
}

class MetaImage : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        s_dir = new TempDir;
        s_ch2_path = new fs::path(test::require_dataset("ch2.nii.gz"));
        s_ch2 = new Volume(read_nifti(*s_ch2_path));
    }
    static void TearDownTestSuite() {
        delete s_dir;
        delete s_ch2;
        delete s_ch2_path;
    }
    /// plastimatch's conversion of ch2 to `file` (.mha or .mhd) with `type`.
    static fs::path convert(const TempDir& dir, const std::string& file, const std::string& type) {
        const auto out = dir / file;
        run("plastimatch convert --input " + quoted(*s_ch2_path) + " --output-img " + quoted(out) +
            " --output-type " + type);
        return out;
    }
    /// Same samples (as doubles) and the same world positions as ch2.
    static void expect_ch2(const Volume& v, const Volume& reference) {
        ASSERT_EQ(v.dims(), reference.dims());
        std::int64_t wrong = 0;
        const auto& d = v.dims();
        for (std::int64_t z = 0; z < d[2]; ++z) {
            for (std::int64_t y = 0; y < d[1]; ++y) {
                for (std::int64_t x = 0; x < d[0]; ++x) {
                    if (v.value_at(x, y, z) != reference.value_at(x, y, z)) ++wrong;
                }
            }
        }
        EXPECT_EQ(wrong, 0) << "voxels differing from the reference";
        for (const Vec3 p : {Vec3{0, 0, 0}, Vec3{180, 0, 0}, Vec3{0, 216, 0}, Vec3{0, 0, 180},
                             Vec3{180, 216, 180}, Vec3{17, 201, 33}}) {
            const Vec3 a = v.affine().apply(p), b = reference.affine().apply(p);
            for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], 1e-4) << "world axis " << i;
        }
    }
    static inline TempDir* s_dir = nullptr;
    static inline fs::path* s_ch2_path = nullptr;
    static inline Volume* s_ch2 = nullptr;
};

TEST_F(MetaImage, ReadsPlastimatchsMhaAndMhdOfEachTypeAsCh2) {
    TempDir dir;
    const struct {
        const char* file;
        const char* plastimatch_type;
        ScalarType type;
    } cases[] = {{"u8.mha", "uchar", ScalarType::u8},
                 {"i16.mhd", "short", ScalarType::i16},
                 {"f32.mha", "float", ScalarType::f32}};
    for (const auto& c : cases) {
        const auto path = convert(dir, c.file, c.plastimatch_type);
        const Volume v = load_volume(path.string());
        EXPECT_EQ(v.type(), c.type) << c.file;
        expect_ch2(v, *s_ch2);
        EXPECT_TRUE(looks_like_volume(path));
        EXPECT_EQ(dataset_name(path), fs::path(c.file).stem().string());
    }
}

TEST_F(MetaImage, TurnsItksLpsIntoRasForARotatedVolume) {
    // A rotated affine (x and y axes swapped, one reversed), whose TransformMatrix is not
    // symmetric, so rows and columns cannot be confused, with a different spacing per axis.
    TempDir dir;
    Volume rotated = *s_ch2;
    rotated.set_spacing({0.8, 1.2, 2});
    rotated.set_affine(Affine{{0, -1.2, 0, 100, 0.8, 0, 0, -120, 0, 0, 2, -70}});
    write_nifti(rotated, dir / "rotated.nii");
    run("plastimatch convert --input " + quoted(dir / "rotated.nii") + " --output-img " +
        quoted(dir / "rotated.mha"));
    const auto header = test::slurp(dir / "rotated.mha").substr(0, 400);
    ASSERT_NE(header.find("TransformMatrix = -0 -1 0 1 -0 0 0 0 1"), std::string::npos) << header;
    expect_ch2(read_metaimage(dir / "rotated.mha"), rotated);
}

TEST_F(MetaImage, ReadsBigEndianCompressedAndHeaderSizeVariants) {
    TempDir dir;
    const auto mhd = convert(dir, "i16.mhd", "short");
    const std::string header = test::slurp(mhd);
    const std::string raw = test::slurp(dir / "i16.raw");
    ASSERT_EQ(raw.size(), 181u * 217 * 181 * 2);

    // Big-endian: the same samples byte-swapped.
    std::string swapped = raw;
    for (std::size_t i = 0; i + 1 < swapped.size(); i += 2) std::swap(swapped[i], swapped[i + 1]);
    write_bytes(dir / "msb.raw", swapped);
    write_bytes(dir / "msb.mhd", replace_line(replace_line(header, "BinaryDataByteOrderMSB",
                                                           "BinaryDataByteOrderMSB = True"),
                                              "ElementDataFile", "ElementDataFile = msb.raw"));
    expect_ch2(read_metaimage(dir / "msb.mhd"), *s_ch2);

    // zlib-compressed, attached (.mha), with and without CompressedDataSize.
    uLongf packed_size = compressBound(raw.size());
    std::string packed(packed_size, '\0');
    ASSERT_EQ(compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size,
                        reinterpret_cast<const Bytef*>(raw.data()), raw.size(), 6),
              Z_OK);
    packed.resize(packed_size);
    const std::string zheader = replace_line(header, "CompressedData", "CompressedData = True");
    write_bytes(dir / "z.mha",
                replace_line(zheader, "ElementDataFile", "ElementDataFile = LOCAL") + packed);
    expect_ch2(read_metaimage(dir / "z.mha"), *s_ch2);
    write_bytes(dir / "zs.mha",
                replace_line(zheader, "ElementDataFile",
                             "CompressedDataSize = " + std::to_string(packed.size()) +
                                 "\nElementDataFile = LOCAL") +
                    packed);
    expect_ch2(read_metaimage(dir / "zs.mha"), *s_ch2);
    // Cut short: the stream's end is missing.
    write_bytes(dir / "cut.mha",
                replace_line(zheader, "ElementDataFile", "ElementDataFile = LOCAL") +
                    packed.substr(0, packed.size() / 2));
    EXPECT_NE(format_error_of([&] {
                  read_metaimage(dir / "cut.mha");
              }).find("the compressed data is corrupt or cut short"),
              std::string::npos);

    // A data file with a 100-byte header of its own: HeaderSize 100, and -1 (the data ends
    // the file).
    write_bytes(dir / "h.raw", std::string(100, 'h') + raw);
    for (const char* size : {"100", "-1"}) {
        write_bytes(dir / "h.mhd", replace_line(header, "ElementDataFile",
                                                std::string("HeaderSize = ") + size +
                                                    "\nElementDataFile = h.raw"));
        expect_ch2(read_metaimage(dir / "h.mhd"), *s_ch2);
    }
}

TEST_F(MetaImage, WidensMetCharAndReadsMetUshort) {
    // plastimatch writes neither type: plastimatch's u8 header with narrowed samples.
    TempDir dir;
    const auto mhd = convert(dir, "u8.mhd", "uchar");
    const std::string header = test::slurp(mhd);
    std::string raw = test::slurp(dir / "u8.raw");
    std::string as_char = raw, as_ushort;
    for (auto& c : as_char) c = static_cast<char>(static_cast<unsigned char>(c) - 128);
    for (unsigned char c : raw) {
        const std::uint16_t v = static_cast<std::uint16_t>(c) * 200;
        as_ushort.push_back(static_cast<char>(v & 0xff));
        as_ushort.push_back(static_cast<char>(v >> 8));
    }
    write_bytes(dir / "c.raw", as_char);
    write_bytes(dir / "c.mhd",
                replace_line(replace_line(header, "ElementType", "ElementType = MET_CHAR"),
                             "ElementDataFile", "ElementDataFile = c.raw"));
    const Volume c = read_metaimage(dir / "c.mhd");
    EXPECT_EQ(c.type(), ScalarType::i16);
    EXPECT_EQ(c.value_at(90, 108, 90), s_ch2->value_at(90, 108, 90) - 128);
    EXPECT_EQ(c.value_range().first, s_ch2->value_range().first - 128);

    write_bytes(dir / "us.raw", as_ushort);
    write_bytes(dir / "us.mhd",
                replace_line(replace_line(header, "ElementType", "ElementType = MET_USHORT"),
                             "ElementDataFile", "ElementDataFile = us.raw"));
    const Volume us = read_metaimage(dir / "us.mhd");
    EXPECT_EQ(us.type(), ScalarType::u16);
    EXPECT_EQ(us.value_at(90, 108, 90), s_ch2->value_at(90, 108, 90) * 200);
    EXPECT_EQ(us.value_range().second, s_ch2->value_range().second * 200);
}

TEST_F(MetaImage, RefusesAnUnsupportedElementTypeByName) {
    TempDir dir;
    const auto path = convert(dir, "uint.mha", "uint");
    EXPECT_EQ(format_error_of([&] { read_metaimage(path); }),
              path.string() +
                  ": unsupported ElementType MET_UINT, expected MET_UCHAR, MET_CHAR, "
                  "MET_USHORT, MET_SHORT or MET_FLOAT (ElementType)");
}

TEST(MetaImageHeader, RefusesMalformedHeadersNamingTheKey) {
    TempDir dir;
    const std::string base =
        "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\n";
    const auto error = [&](const std::string& text) {
        write_bytes(dir / "bad.mha", text);
        return format_error_of([&] { read_metaimage(dir / "bad.mha"); });
    };
    const std::string name = (dir / "bad.mha").string();
    EXPECT_EQ(error(base + "ElementDataFile = LOCAL\n" + std::string(23, 'x')),
              name + ": truncated: 23 bytes of samples, DimSize and ElementType need 24 (DimSize)");
    EXPECT_EQ(error(base + "ElementDataFile = LIST\n"),
              name +
                  ": ElementDataFile LIST: slice lists and file patterns are not read; give LOCAL "
                  "or one data file (ElementDataFile)");
    EXPECT_EQ(
        error(base + "ElementDataFile = missing.raw\n").find(name + ": cannot read the data file"),
        0u);
    EXPECT_EQ(error("ObjectType = Image\nNDims = 4\nDimSize = 4 3 2 1\nElementDataFile = LOCAL\n"),
              name + ": NDims 4, expected 3 (or 2: one slice) (NDims)");
    EXPECT_EQ(
        error(base + "ElementNumberOfChannels = 3\nElementDataFile = LOCAL\n"),
        name + ": ElementNumberOfChannels 3, only one channel is read (ElementNumberOfChannels)");
    EXPECT_EQ(error(base + "ElementSpacing = 1 0 1\nElementDataFile = LOCAL\n"),
              name + ": each ElementSpacing must be > 0 (ElementSpacing)");
    EXPECT_EQ(error("ObjectType = Image\nNDims = 3\nDimSize = 4 3 99999\nElementType = "
                    "MET_UCHAR\nElementDataFile = LOCAL\n")
                  .find(": DimSize 4 3 99999 is not 3 sizes in [1, 16384] (DimSize)"),
              name.size());
    EXPECT_EQ(error("ObjectType = Mesh\nElementDataFile = LOCAL\n"),
              name + ": ObjectType Mesh, expected Image (ObjectType)");
    EXPECT_EQ(error(base),
              name +
                  ": the header ends without ElementDataFile, which must be its last key "
                  "(ElementDataFile)");
}

TEST(MetaImageHeader, ReadsATwoDimensionalImageAsOneSlice) {
    TempDir dir;
    write_bytes(dir / "s.mha",
                "ObjectType = Image\nNDims = 2\nDimSize = 3 2\nElementSpacing = 0.5 2\n"
                "Offset = 10 20\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" +
                    std::string("\x01\x02\x03\x04\x05\x06", 6));
    const Volume v = read_metaimage(dir / "s.mha");
    EXPECT_EQ(v.dims(), (Dims3{3, 2, 1}));
    EXPECT_EQ(v.value_at(2, 1, 0), 6);
    // LPS (10, 20, 0) is RAS (-10, -20, 0); +x in LPS is -x in RAS.
    EXPECT_EQ(v.affine().apply({1, 1, 0}), (Vec3{-10.5, -22, 0}));
}

}  // namespace
}  // namespace fovea::common
