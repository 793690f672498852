// Volume readers and writers (common/volume/volume_io.hpp): every format read back exactly,
// and malformed files refused with the error that names what is wrong.
//
// Files are made here: NIfTI and .den headers byte by byte, NRRD headers as text, raw files
// with their sidecars, image stacks through OpenImageIO, and gzip streams through zlib.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common {
namespace {

using test::random_volume;
using test::TempDir;
using Bytes = std::vector<unsigned char>;

// The byte-level fixtures below are written in this host's order, which the formats call
// little-endian; the big-endian cases swap explicitly.
static_assert(std::endian::native == std::endian::little);

constexpr ScalarType all_types[] = {ScalarType::u8, ScalarType::u16, ScalarType::i16,
                                    ScalarType::f32};
constexpr Dims3 odd_dims{7, 5, 3};

/// The FormatError message `f` throws; a test failure when it throws nothing.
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

void write_file(const std::filesystem::path& path, const Bytes& bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
}

void write_text(const std::filesystem::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

Bytes read_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(in), {});
}

Bytes sample_bytes(const Volume& v) {
    const auto b = v.bytes();
    return Bytes(reinterpret_cast<const unsigned char*>(b.data()),
                 reinterpret_cast<const unsigned char*>(b.data()) + b.size());
}

/// The samples with each one's bytes reversed (big-endian on this host).
Bytes swapped_sample_bytes(const Volume& v) {
    Bytes b = sample_bytes(v);
    const std::size_t w = bytes_per_sample(v.type());
    for (std::size_t i = 0; i < b.size(); i += w) std::reverse(b.begin() + i, b.begin() + i + w);
    return b;
}

void append(Bytes& to, const Bytes& more) { to.insert(to.end(), more.begin(), more.end()); }

/// `value` with its bytes reversed (std::byteswap is C++23).
template <class T>
T byte_swapped(T value) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    std::reverse(b, b + sizeof(T));
    std::memcpy(&value, b, sizeof(T));
    return value;
}

template <class T>
void put(Bytes& b, std::size_t offset, T value) {
    std::memcpy(b.data() + offset, &value, sizeof(T));
}

/// A gzip stream (not zlib's own format) of `data`, through zlib's gz* functions.
void write_gzip(const std::filesystem::path& path, const Bytes& data, const char* mode = "wb") {
    gzFile gz = gzopen(path.string().c_str(), mode);
    ASSERT_NE(gz, nullptr);
    ASSERT_EQ(gzwrite(gz, data.data(), static_cast<unsigned>(data.size())),
              static_cast<int>(data.size()));
    ASSERT_EQ(gzclose(gz), Z_OK);
}

/// Overwrites `count` bytes in the middle of a file with a fixed junk pattern.
void corrupt_middle(const std::filesystem::path& path, std::size_t count) {
    Bytes b = read_file(path);
    ASSERT_GT(b.size(), count * 2 + 64);
    const std::size_t at = b.size() / 2;
    for (std::size_t i = 0; i < count; ++i) b[at + i] = static_cast<unsigned char>(0xA5 ^ (i * 37));
    write_file(path, b);
}

/// A smooth volume: compresses well, so gzip uses Huffman blocks that damage breaks loudly.
Volume smooth_volume(const Dims3& dims, ScalarType type) {
    Volume v(dims, type);
    visit_samples(v, [&](auto& s) {
        using T = typename std::decay_t<decltype(s)>::value_type;
        for (std::size_t i = 0; i < s.size(); ++i) s[i] = static_cast<T>((i / 97) % 100);
    });
    return v;
}

int nifti_datatype(ScalarType t) {
    switch (t) {
        case ScalarType::u8:
            return 2;
        case ScalarType::u16:
            return 512;
        case ScalarType::i16:
            return 4;
        case ScalarType::f32:
            return 16;
    }
    return 0;
}

/// The fields of a NIfTI-1 header the tests vary (offsets from nifti1.h).
struct Nifti1Header {
    std::array<std::int16_t, 8> dim{3, 7, 5, 3, 1, 1, 1, 1};
    std::int16_t datatype = 2;
    std::int16_t bitpix = 8;
    std::array<float, 8> pixdim{1, 1, 1, 1, 0, 0, 0, 0};
    float vox_offset = 352;
    float scl_slope = 0, scl_inter = 0;
    std::int16_t qform_code = 0, sform_code = 0;
    std::array<float, 3> quatern{0, 0, 0}, qoffset{0, 0, 0};
    std::array<float, 12> srow{};

    /// 348 header bytes, the 4-byte extension flag, then nothing.
    Bytes bytes() const {
        Bytes b(352, 0);
        put<std::int32_t>(b, 0, 348);
        for (int i = 0; i < 8; ++i) put(b, 40 + 2 * i, dim[i]);
        put(b, 70, datatype);
        put(b, 72, bitpix);
        for (int i = 0; i < 8; ++i) put(b, 76 + 4 * i, pixdim[i]);
        put(b, 108, vox_offset);
        put(b, 112, scl_slope);
        put(b, 116, scl_inter);
        put(b, 252, qform_code);
        put(b, 254, sform_code);
        for (int i = 0; i < 3; ++i) put(b, 256 + 4 * i, quatern[i]);
        for (int i = 0; i < 3; ++i) put(b, 268 + 4 * i, qoffset[i]);
        for (int i = 0; i < 12; ++i) put(b, 280 + 4 * i, srow[i]);
        std::memcpy(b.data() + 344, "n+1\0", 4);
        return b;
    }
};

Nifti1Header nifti1_for(const Volume& v) {
    Nifti1Header h;
    for (int i = 0; i < 3; ++i) h.dim[i + 1] = static_cast<std::int16_t>(v.dims()[i]);
    h.datatype = static_cast<std::int16_t>(nifti_datatype(v.type()));
    h.bitpix = static_cast<std::int16_t>(8 * bytes_per_sample(v.type()));
    return h;
}

/// The fields of a NIfTI-2 header the tests vary (offsets from nifti2.h).
struct Nifti2Header {
    std::array<std::int64_t, 8> dim{3, 7, 5, 3, 1, 1, 1, 1};
    std::int16_t datatype = 16;
    std::int16_t bitpix = 32;
    std::array<double, 8> pixdim{1, 1, 1, 1, 0, 0, 0, 0};
    std::int64_t vox_offset = 544;
    std::int32_t sform_code = 0;
    std::array<double, 12> srow{};

    Bytes bytes() const {
        Bytes b(544, 0);
        put<std::int32_t>(b, 0, 540);
        std::memcpy(b.data() + 4, "n+2\0\r\n\032\n", 8);
        put(b, 12, datatype);
        put(b, 14, bitpix);
        for (int i = 0; i < 8; ++i) put(b, 16 + 8 * i, dim[i]);
        for (int i = 0; i < 8; ++i) put(b, 104 + 8 * i, pixdim[i]);
        put(b, 168, vox_offset);
        put(b, 348, sform_code);
        for (int i = 0; i < 12; ++i) put(b, 400 + 8 * i, srow[i]);
        return b;
    }
};

/// An affine with rotation, uneven spacing and translation, every entry exact in float.
Affine tilted_affine() { return Affine{{0, -1.5, 0, 10.25, 0.5, 0, 0, -20.5, 0, 0, 2, 3.75}}; }

void expect_same_geometry(const Volume& got, const Volume& want) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(got.spacing()[i], want.spacing()[i], 1e-6) << i;
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(got.affine().m[i], want.affine().m[i], 1e-6) << i;
}

Volume geometric_random_volume(ScalarType type, std::uint32_t seed) {
    auto v = random_volume(odd_dims, type, seed);
    v.set_spacing({0.5, 1.5, 2});
    v.set_affine(tilted_affine());
    return v;
}

// ---------------------------------------------------------------------------------------------
// Dispatch and names

TEST(DatasetName, DropsTheFormatsExtensions) {
    EXPECT_EQ(dataset_name("ch2.nii.gz"), "ch2");
    EXPECT_EQ(dataset_name("datasets/brainsmall.den"), "brainsmall");
    EXPECT_EQ(dataset_name("/x/scan.v2.nii"), "scan.v2");
    EXPECT_EQ(dataset_name("head.nhdr"), "head");
    EXPECT_EQ(dataset_name("head.nrrd"), "head");
    EXPECT_EQ(dataset_name("vol.raw"), "vol");
    EXPECT_EQ(dataset_name("stack.tiff"), "stack");
    EXPECT_EQ(dataset_name("LOUD.NII.GZ"), "LOUD");
}

TEST(DatasetName, IsTheFolderNameForAStack) {
    TempDir dir;
    std::filesystem::create_directory(dir / "slices");
    EXPECT_EQ(dataset_name(dir / "slices"), "slices");
    EXPECT_EQ(dataset_name((dir / "slices").string() + "/"), "slices");
}

TEST(LooksLikeVolume, KnowsTheReadableExtensions) {
    for (const char* f :
         {"a.nii", "a.nii.gz", "a.hdr", "a.nrrd", "a.nhdr", "a.den", "a.raw", "a.tif", "a.TIFF"}) {
        EXPECT_TRUE(looks_like_volume(f)) << f;
    }
    for (const char* f : {"a.json", "a.raw.json", "a.png", "a.img", "a.txt", "nii", "a.gz"}) {
        EXPECT_FALSE(looks_like_volume(f)) << f;
    }
}

TEST(LoadVolume, RefusesMissingFilesAndUnknownExtensions) {
    TempDir dir;
    EXPECT_EQ(format_error_of([&] { load_volume((dir / "none.nii.gz").string()); }),
              (dir / "none.nii.gz").string() + ": no such file or folder");
    write_text(dir / "notes.xyz", "hello");
    EXPECT_NE(format_error_of([&] {
                  load_volume((dir / "notes.xyz").string());
              }).find("unknown volume format"),
              std::string::npos);
}

TEST(LoadVolume, DispatchesByExtensionAndRecordsTheSource) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u16, 3);
    for (const char* name : {"v.nii", "v.nii.gz", "v.nrrd", "v.nhdr"}) {
        write_volume(v, dir / name);
        const auto back = load_volume((dir / name).string());
        EXPECT_EQ(back, v) << name;
        EXPECT_EQ(back.source(), (dir / name).string());
    }
}

TEST(WriteVolume, RefusesAnUnknownExtension) {
    TempDir dir;
    EXPECT_NE(format_error_of([&] {
                  write_volume(random_volume(odd_dims, ScalarType::u8), dir / "v.png");
              }).find("cannot write this format"),
              std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// NIfTI

TEST(NiftiIo, WrittenFilesReadBackExactlyForEveryType) {
    TempDir dir;
    std::uint32_t seed = 10;
    for (auto type : all_types) {
        const auto v = geometric_random_volume(type, seed++);
        for (const char* name : {"v.nii", "v.nii.gz"}) {
            write_nifti(v, dir / name);
            const auto back = read_nifti(dir / name);
            EXPECT_EQ(back, v) << name << " " << to_string(type);
            EXPECT_EQ(back.type(), type);
            expect_same_geometry(back, v);
        }
    }
}

TEST(NiftiIo, ReadsAHandMadeNifti1WithoutTransformsFromPixdims) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::i16, 4);
    auto h = nifti1_for(v);
    h.pixdim = {1, -0.75f, 1.25f, 3, 0, 0, 0, 0};
    Bytes file = h.bytes();
    append(file, sample_bytes(v));
    write_file(dir / "h.nii", file);
    const auto back = read_nifti(dir / "h.nii");
    EXPECT_EQ(back, v);
    EXPECT_EQ(back.spacing(), (Vec3{0.75, 1.25, 3}));
    EXPECT_EQ(back.affine(), Affine::from_spacing({0.75, 1.25, 3}));
}

TEST(NiftiIo, TakesTheQformWhenNoSformIsSet) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 5);
    auto h = nifti1_for(v);
    h.pixdim = {1, 2, 3, 4, 0, 0, 0, 0};
    h.qform_code = 1;
    h.qoffset = {10, 20, 30};
    Bytes file = h.bytes();
    append(file, sample_bytes(v));
    write_file(dir / "q.nii", file);
    const auto back = read_nifti(dir / "q.nii");
    const Affine want{{2, 0, 0, 10, 0, 3, 0, 20, 0, 0, 4, 30}};
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(back.affine().m[i], want.m[i], 1e-6) << i;
}

TEST(NiftiIo, PrefersTheSformOverTheQform) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 6);
    auto h = nifti1_for(v);
    h.qform_code = 1;
    h.qoffset = {10, 20, 30};
    h.sform_code = 2;
    h.srow = {0, -1.5, 0, 10.25, 0.5, 0, 0, -20.5, 0, 0, 2, 3.75};
    Bytes file = h.bytes();
    append(file, sample_bytes(v));
    write_file(dir / "s.nii", file);
    EXPECT_EQ(read_nifti(dir / "s.nii").affine(), tilted_affine());
}

TEST(NiftiIo, ReadsAHandMadeNifti2) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::f32, 7);
    Nifti2Header h;
    h.pixdim = {1, 0.5, 1.5, 2, 0, 0, 0, 0};
    h.sform_code = 1;
    h.srow = {0, -1.5, 0, 10.25, 0.5, 0, 0, -20.5, 0, 0, 2, 3.75};
    Bytes file = h.bytes();
    append(file, sample_bytes(v));
    write_file(dir / "n2.nii", file);
    const auto back = read_nifti(dir / "n2.nii");
    EXPECT_EQ(back, v);
    EXPECT_EQ(back.spacing(), (Vec3{0.5, 1.5, 2}));
    EXPECT_EQ(back.affine(), tilted_affine());
}

TEST(NiftiIo, AcceptsAFourDimensionalFileWithOneTimePoint) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u16, 8);
    auto h = nifti1_for(v);
    h.dim[0] = 4;
    Bytes file = h.bytes();
    append(file, sample_bytes(v));
    write_file(dir / "t1.nii", file);
    EXPECT_EQ(read_nifti(dir / "t1.nii"), v);
}

TEST(NiftiIo, RefusesSeveralTimePoints) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 9);
    auto h = nifti1_for(v);
    h.dim[0] = 4;
    h.dim[4] = 2;
    Bytes file = h.bytes();
    append(file, sample_bytes(v));
    append(file, sample_bytes(v));
    write_file(dir / "t2.nii", file);
    EXPECT_EQ(format_error_of([&] { read_nifti(dir / "t2.nii"); }),
              (dir / "t2.nii").string() +
                  ": dimension 4 has size 2, only single 3-D volumes are read (dim[4])");
}

TEST(NiftiIo, RefusesTruncatedData) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u16, 11);
    Bytes file = nifti1_for(v).bytes();
    append(file, sample_bytes(v));
    file.resize(file.size() - 3);
    write_file(dir / "short.nii", file);
    EXPECT_EQ(format_error_of([&] { read_nifti(dir / "short.nii"); }),
              (dir / "short.nii").string() +
                  ": truncated: 559 bytes, the header needs 352 + 210 (vox_offset, dim)");
}

TEST(NiftiIo, RefusesDimsThatDoNotMatchTheBytes) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 12);
    auto h = nifti1_for(v);
    h.dim[3] = 4;  // claims 7x5x4, holds 7x5x3
    Bytes file = h.bytes();
    append(file, sample_bytes(v));
    write_file(dir / "dims.nii", file);
    EXPECT_NE(format_error_of([&] { read_nifti(dir / "dims.nii"); }).find(": truncated: "),
              std::string::npos);
}

TEST(NiftiIo, RefusesUnsupportedDatatypesByName) {
    TempDir dir;
    struct Case {
        std::int16_t datatype, bitpix;
        const char* name;
    };
    for (const Case c : {Case{64, 64, "FLOAT64"}, Case{8, 32, "INT32"}, Case{128, 24, "RGB24"}}) {
        auto h = nifti1_for(random_volume(odd_dims, ScalarType::u8));
        h.datatype = c.datatype;
        h.bitpix = c.bitpix;
        Bytes file = h.bytes();
        file.resize(file.size() + 105 * c.bitpix / 8);
        write_file(dir / "t.nii", file);
        EXPECT_EQ(format_error_of([&] { read_nifti(dir / "t.nii"); }),
                  (dir / "t.nii").string() + ": unsupported datatype " + c.name + " (" +
                      std::to_string(c.datatype) +
                      "), expected UINT8, UINT16, INT16 or FLOAT32 (datatype)");
    }
}

TEST(NiftiIo, RefusesIntensityScalingButAcceptsTheIdentity) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::i16, 13);
    auto h = nifti1_for(v);
    h.scl_slope = 2;
    h.scl_inter = 0;
    Bytes file = h.bytes();
    append(file, sample_bytes(v));
    write_file(dir / "scaled.nii", file);
    EXPECT_NE(format_error_of([&] {
                  read_nifti(dir / "scaled.nii");
              }).find("intensity scaling (slope 2.000000, intercept 0.000000) is not supported"),
              std::string::npos);

    h.scl_slope = 1;
    h.scl_inter = -1024;
    file = h.bytes();
    append(file, sample_bytes(v));
    write_file(dir / "offset.nii", file);
    EXPECT_NE(format_error_of([&] { read_nifti(dir / "offset.nii"); }).find("(scl_slope)"),
              std::string::npos);

    // Slope 1 with no intercept is no scaling, nor is slope 0 (the standard ignores inter).
    for (const auto& [slope, inter] : {std::pair{1.0f, 0.0f}, std::pair{0.0f, 5.0f}}) {
        h.scl_slope = slope;
        h.scl_inter = inter;
        file = h.bytes();
        append(file, sample_bytes(v));
        write_file(dir / "plain.nii", file);
        EXPECT_EQ(read_nifti(dir / "plain.nii"), v);
    }
}

TEST(NiftiIo, RefusesHugeDimsWithoutAllocating) {
    TempDir dir;
    // NIfTI-1 dims are int16: the largest is still above our side limit.
    auto h1 = nifti1_for(random_volume(odd_dims, ScalarType::u8));
    h1.dim = {3, 32767, 32767, 32767, 1, 1, 1, 1};
    write_file(dir / "big1.nii", h1.bytes());
    EXPECT_EQ(format_error_of([&] { read_nifti(dir / "big1.nii"); }),
              (dir / "big1.nii").string() + " (dim): dimension x = 32767 is outside [1, 16384]");

    Nifti2Header h2;
    const std::int64_t side = std::int64_t{1} << 30;
    h2.dim = {3, side, side, side, 1, 1, 1, 1};
    write_file(dir / "big2.nii", h2.bytes());
    EXPECT_EQ(
        format_error_of([&] { read_nifti(dir / "big2.nii"); }),
        (dir / "big2.nii").string() + " (dim): dimension x = 1073741824 is outside [1, 16384]");

    // Within each side limit but 2^32 voxels in all.
    h2.dim = {3, 16384, 16384, 16, 1, 1, 1, 1};
    write_file(dir / "big3.nii", h2.bytes());
    EXPECT_NE(format_error_of([&] { read_nifti(dir / "big3.nii"); }).find("exceed the limit"),
              std::string::npos);
}

TEST(NiftiIo, RefusesACompressedFileTooSmallForItsHeader) {
    TempDir dir;
    auto h = nifti1_for(random_volume(odd_dims, ScalarType::u8));
    h.dim = {3, 16384, 16384, 8, 1, 1, 1, 1};
    write_gzip(dir / "bomb.nii.gz", h.bytes());
    EXPECT_NE(format_error_of([&] {
                  read_nifti(dir / "bomb.nii.gz");
              }).find("compressed bytes cannot hold"),
              std::string::npos);
}

TEST(NiftiIo, RefusesACorruptGzipStream) {
    TempDir dir;
    const auto v = smooth_volume({64, 64, 32}, ScalarType::u16);
    write_nifti(v, dir / "c.nii.gz");
    ASSERT_EQ(read_nifti(dir / "c.nii.gz"), v);
    corrupt_middle(dir / "c.nii.gz", 16);
    EXPECT_NE(format_error_of([&] {
                  read_nifti(dir / "c.nii.gz");
              }).find(": corrupt or truncated gzip stream: "),
              std::string::npos);
}

TEST(NiftiIo, RefusesATruncatedGzipStream) {
    TempDir dir;
    const auto v = smooth_volume({64, 64, 32}, ScalarType::u8);
    write_nifti(v, dir / "t.nii.gz");
    Bytes b = read_file(dir / "t.nii.gz");
    b.resize(b.size() / 2);
    write_file(dir / "t.nii.gz", b);
    EXPECT_NE(format_error_of([&] {
                  read_nifti(dir / "t.nii.gz");
              }).find(": corrupt or truncated gzip stream: "),
              std::string::npos);
}

TEST(NiftiIo, RefusesMissingAndNonNiftiFiles) {
    TempDir dir;
    EXPECT_EQ(format_error_of([&] { read_nifti(dir / "none.nii"); }),
              (dir / "none.nii").string() + ": no such file");
    write_text(dir / "text.nii", std::string(400, 'x'));
    EXPECT_NE(format_error_of([&] {
                  read_nifti(dir / "text.nii");
              }).find("not a readable NIfTI-1/NIfTI-2 header"),
              std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// NRRD

std::string nrrd_type_name(ScalarType t) {
    switch (t) {
        case ScalarType::u8:
            return "uchar";
        case ScalarType::u16:
            return "ushort";
        case ScalarType::i16:
            return "short";
        case ScalarType::f32:
            return "float";
    }
    return "";
}

/// A NRRD0004 header for `v` with the given encoding and extra lines.
std::string nrrd_header(const Volume& v, const std::string& encoding, const std::string& extra,
                        const std::string& endian = "little") {
    const auto& d = v.dims();
    return "NRRD0004\ntype: " + nrrd_type_name(v.type()) +
           "\ndimension: 3\nsizes: " + std::to_string(d[0]) + " " + std::to_string(d[1]) + " " +
           std::to_string(d[2]) + "\nendian: " + endian + "\nencoding: " + encoding + "\n" + extra;
}

TEST(NrrdIo, WrittenFilesReadBackExactlyForEveryType) {
    TempDir dir;
    std::uint32_t seed = 20;
    for (auto type : all_types) {
        const auto v = geometric_random_volume(type, seed++);
        for (const char* name : {"v.nrrd", "v.nhdr"}) {
            write_nrrd(v, dir / name);
            const auto back = read_nrrd(dir / name);
            EXPECT_EQ(back, v) << name << " " << to_string(type);
            expect_same_geometry(back, v);
        }
    }
    // .nrrd is written gzip-compressed, .nhdr as raw beside it.
    EXPECT_NE(read_file(dir / "v.nrrd").size(), 0u);
    const std::string nhdr(reinterpret_cast<const char*>(read_file(dir / "v.nhdr").data()),
                           read_file(dir / "v.nhdr").size());
    EXPECT_NE(nhdr.find("encoding: raw"), std::string::npos);
    EXPECT_NE(nhdr.find("data file: "), std::string::npos);
}

TEST(NrrdIo, ReadsAttachedRawInBothByteOrders) {
    TempDir dir;
    std::uint32_t seed = 30;
    for (auto type : all_types) {
        const auto v = random_volume(odd_dims, type, seed++);
        std::string text = nrrd_header(v, "raw", "spacings: 0.5 1.5 2\n") + "\n";
        Bytes little(text.begin(), text.end());
        append(little, sample_bytes(v));
        write_file(dir / "le.nrrd", little);
        const auto back = read_nrrd(dir / "le.nrrd");
        EXPECT_EQ(back, v) << to_string(type);
        EXPECT_EQ(back.spacing(), (Vec3{0.5, 1.5, 2}));
        EXPECT_EQ(back.affine(), Affine::from_spacing({0.5, 1.5, 2}));

        text = nrrd_header(v, "raw", "", "big") + "\n";
        Bytes big(text.begin(), text.end());
        append(big, swapped_sample_bytes(v));
        write_file(dir / "be.nrrd", big);
        EXPECT_EQ(read_nrrd(dir / "be.nrrd"), v) << to_string(type);
    }
}

TEST(NrrdIo, ReadsAttachedGzipWrittenByZlib) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::i16, 40);
    write_text(dir / "g.nrrd", nrrd_header(v, "gzip", "") + "\n");
    write_gzip(dir / "g.nrrd", sample_bytes(v), "ab");
    EXPECT_EQ(read_nrrd(dir / "g.nrrd"), v);
}

TEST(NrrdIo, ReadsDetachedRawAndGzipData) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::f32, 41);
    write_text(dir / "d.nhdr", nrrd_header(v, "raw", "data file: d.raw\n"));
    write_file(dir / "d.raw", sample_bytes(v));
    EXPECT_EQ(read_nrrd(dir / "d.nhdr"), v);

    write_text(dir / "z.nhdr", nrrd_header(v, "gzip", "data file: z.raw.gz\n"));
    write_gzip(dir / "z.raw.gz", sample_bytes(v));
    EXPECT_EQ(read_nrrd(dir / "z.nhdr"), v);
}

TEST(NrrdIo, TakesTheAffineFromSpaceDirectionsAndOrigin) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 42);
    const std::string space =
        "space: right-anterior-superior\n"
        "space directions: (0,0.5,0) (-1.5,0,0) (0,0,2)\n"
        "space origin: (10.25,-20.5,3.75)\n";
    std::string text = nrrd_header(v, "raw", space) + "\n";
    Bytes file(text.begin(), text.end());
    append(file, sample_bytes(v));
    write_file(dir / "s.nrrd", file);
    const auto back = read_nrrd(dir / "s.nrrd");
    EXPECT_EQ(back.affine(), tilted_affine());
    EXPECT_EQ(back.spacing(), (Vec3{0.5, 1.5, 2}));
}

TEST(NrrdIo, ConvertsLpsLasAndScannerSpacesToRasWorld) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 44);
    // The tilted affine, written in each frame as that frame's numbers.
    const struct {
        const char* space;
        double sx, sy;  // sign of the file's x and y against RAS
    } cases[] = {{"left-posterior-superior", -1, -1},
                 {"left-anterior-superior", -1, 1},
                 {"scanner-xyz", -1, -1},
                 {"right-anterior-superior", 1, 1}};
    for (const auto& c : cases) {
        char header[512];
        std::snprintf(header, sizeof header,
                      "space: %s\nspace directions: (0,%g,0) (%g,0,0) (0,0,2)\n"
                      "space origin: (%g,%g,3.75)\n",
                      c.space, 0.5 * c.sy, -1.5 * c.sx, 10.25 * c.sx, -20.5 * c.sy);
        std::string text = nrrd_header(v, "raw", header) + "\n";
        Bytes file(text.begin(), text.end());
        append(file, sample_bytes(v));
        write_file(dir / "s.nrrd", file);
        EXPECT_EQ(read_nrrd(dir / "s.nrrd").affine(), tilted_affine()) << c.space;
    }
}

TEST(NrrdIo, WritesLeftPosteriorSuperiorAsSlicerAndItkExpect) {
    TempDir dir;
    auto v = random_volume(odd_dims, ScalarType::u8, 45);
    v.set_affine(tilted_affine());
    write_nrrd(v, dir / "w.nhdr");
    const auto bytes = read_file(dir / "w.nhdr");
    const std::string header(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    EXPECT_NE(header.find("space: left-posterior-superior"), std::string::npos) << header;
    // RAS (0, 0.5, 0) is LPS (0, -0.5, 0); the origin (10.25, -20.5, 3.75) is (-10.25, 20.5, 3.75).
    EXPECT_NE(header.find("space directions: (0,-0.5,0) (1.5,0,0) (0,0,2)"), std::string::npos)
        << header;
    EXPECT_NE(header.find("space origin: (-10.25,20.5,3.75)"), std::string::npos) << header;
    EXPECT_EQ(read_nrrd(dir / "w.nhdr").affine(), tilted_affine());
}

TEST(NrrdIo, AcceptsALeadingAxisOfSizeOne) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u16, 43);
    std::string text =
        "NRRD0004\ntype: ushort\ndimension: 4\nsizes: 1 7 5 3\nendian: little\nencoding: raw\n\n";
    Bytes file(text.begin(), text.end());
    append(file, sample_bytes(v));
    write_file(dir / "v.nrrd", file);
    EXPECT_EQ(read_nrrd(dir / "v.nrrd"), v);
}

TEST(NrrdIo, RefusesOtherDimensions) {
    TempDir dir;
    write_text(dir / "2d.nrrd",
               "NRRD0004\ntype: uchar\ndimension: 2\nsizes: 4 4\nencoding: raw\n\n" +
                   std::string(16, 'a'));
    EXPECT_EQ(format_error_of([&] { read_nrrd(dir / "2d.nrrd"); }),
              (dir / "2d.nrrd").string() +
                  ": 2 dimensions, expected 3 (or 4 with the first axis of size 1) (dimension)");
}

TEST(NrrdIo, RefusesTruncatedRawDataAttachedOrDetached) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u16, 44);
    std::string text = nrrd_header(v, "raw", "") + "\n";
    Bytes file(text.begin(), text.end());
    append(file, sample_bytes(v));
    file.resize(file.size() - 1);
    write_file(dir / "short.nrrd", file);
    EXPECT_EQ(format_error_of([&] { read_nrrd(dir / "short.nrrd"); }),
              (dir / "short.nrrd").string() +
                  ": truncated: 209 bytes of raw data, the header needs 210 (sizes)");

    write_text(dir / "short.nhdr", nrrd_header(v, "raw", "data file: short.raw\n"));
    Bytes data = sample_bytes(v);
    data.resize(100);
    write_file(dir / "short.raw", data);
    EXPECT_EQ(format_error_of([&] { read_nrrd(dir / "short.nhdr"); }),
              (dir / "short.nhdr").string() +
                  ": truncated: 100 bytes of raw data, the header needs 210 (sizes)");
}

TEST(NrrdIo, RefusesUnsupportedTypesByName) {
    TempDir dir;
    const std::pair<const char*, const char*> types[] = {
        {"double", "double"}, {"int", "int"}, {"uint", "unsigned int"}, {"int8", "signed char"}};
    for (const auto& [type, teem_name] : types) {
        write_text(dir / "t.nrrd", std::string("NRRD0004\ntype: ") + type +
                                       "\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
                                       "endian: little\n\n" +
                                       std::string(64, 'a'));
        EXPECT_EQ(format_error_of([&] { read_nrrd(dir / "t.nrrd"); }),
                  (dir / "t.nrrd").string() + ": unsupported type " + teem_name +
                      ", expected uchar, ushort, short or float (type)");
    }
}

TEST(NrrdIo, RefusesHugeSizesWithoutAllocating) {
    TempDir dir;
    write_text(dir / "big.nrrd",
               "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1073741824 2 2\nencoding: raw\n\nab");
    EXPECT_EQ(
        format_error_of([&] { read_nrrd(dir / "big.nrrd"); }),
        (dir / "big.nrrd").string() + " (sizes): dimension x = 1073741824 is outside [1, 16384]");
    // Sides whose product overflows 64 bits: Teem itself refuses the header.
    write_text(dir / "huge.nrrd",
               "NRRD0004\ntype: float\ndimension: 3\nsizes: 1073741824 1073741824 1073741824\n"
               "encoding: gzip\n\nab");
    EXPECT_EQ(format_error_of([&] {
                  read_nrrd(dir / "huge.nrrd");
              }).rfind((dir / "huge.nrrd").string(), 0),
              0u);
    // Gzip data far too small for what the header claims.
    write_text(dir / "bomb.nrrd",
               "NRRD0004\ntype: float\ndimension: 3\nsizes: 4096 4096 64\nendian: little\n"
               "encoding: gzip\n\n");
    write_gzip(dir / "bomb.nrrd", Bytes(100, 0), "ab");
    EXPECT_NE(
        format_error_of([&] { read_nrrd(dir / "bomb.nrrd"); }).find("compressed bytes cannot hold"),
        std::string::npos);
}

TEST(NrrdIo, RefusesACorruptOrTruncatedGzipStream) {
    TempDir dir;
    const auto v = smooth_volume({64, 64, 32}, ScalarType::u16);
    write_nrrd(v, dir / "c.nrrd");
    ASSERT_EQ(read_nrrd(dir / "c.nrrd"), v);
    corrupt_middle(dir / "c.nrrd", 16);
    const auto message = format_error_of([&] { read_nrrd(dir / "c.nrrd"); });
    EXPECT_NE(message.find(": corrupt or truncated gzip data: "), std::string::npos) << message;

    // Detached gzip data cut in half.
    write_text(dir / "t.nhdr", nrrd_header(v, "gzip", "data file: t.raw.gz\n"));
    write_gzip(dir / "t.raw.gz", sample_bytes(v));
    ASSERT_EQ(read_nrrd(dir / "t.nhdr"), v);
    Bytes gz = read_file(dir / "t.raw.gz");
    gz.resize(gz.size() / 2);
    write_file(dir / "t.raw.gz", gz);
    EXPECT_NE(format_error_of([&] {
                  read_nrrd(dir / "t.nhdr");
              }).find(": corrupt or truncated gzip data: "),
              std::string::npos);
}

TEST(NrrdIo, IncludesTeemsReasonForABadHeader) {
    TempDir dir;
    write_text(dir / "bad.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2\n\n");
    const auto message = format_error_of([&] { read_nrrd(dir / "bad.nrrd"); });
    EXPECT_EQ(message.rfind((dir / "bad.nrrd").string() + ": cannot read the NRRD header: ", 0),
              0u);
    EXPECT_NE(message.find("nrrd"), std::string::npos) << message;
}

TEST(NrrdIo, RefusesWhatTeemWouldReadAsAnotherFormat) {
    // Teem takes a table of numbers for its plain-text format (and leaks on a bad one).
    TempDir dir;
    for (const char* text : {"2 3 4\n5 6 7\n", "P5\n2 2\n255\nabcd", ""}) {
        write_text(dir / "t.nrrd", text);
        EXPECT_EQ(format_error_of([&] { read_nrrd(dir / "t.nrrd"); }),
                  (dir / "t.nrrd").string() +
                      ": not a NRRD file: it does not begin with the magic NRRD0001 to NRRD0009 "
                      "(header)")
            << text;
    }
}

TEST(NrrdIo, RefusesAMissingFile) {
    TempDir dir;
    EXPECT_EQ(format_error_of([&] { read_nrrd(dir / "none.nrrd"); }),
              (dir / "none.nrrd").string() + ": no such file");
}

// ---------------------------------------------------------------------------------------------
// VolPack .den

/// A .den file: 29 int16 fields, the int32 map_length, the densities; `swap` writes it in
/// the other byte order.
Bytes den_file(const Dims3& dims, const Bytes& densities, bool swap = false,
               std::int32_t map_length = -1, std::int16_t version = 1) {
    std::array<std::int16_t, 29> f{};
    f[0] = version;
    for (int i = 0; i < 3; ++i) {
        f[1 + 3 + i] = static_cast<std::int16_t>(dims[i] - 1);  // orig_max
        f[1 + 6 + i] = static_cast<std::int16_t>(dims[i]);      // orig_len
        f[1 + 24 + i] = static_cast<std::int16_t>(dims[i]);     // map_len
    }
    f[28] = 3;
    if (map_length < 0) map_length = static_cast<std::int32_t>(voxel_count(dims));
    Bytes b(62);
    for (int i = 0; i < 29; ++i) {
        const auto u = static_cast<std::uint16_t>(swap ? byte_swapped(f[i]) : f[i]);
        put(b, 2 * i, u);
    }
    put(b, 58, swap ? byte_swapped(map_length) : map_length);
    append(b, densities);
    return b;
}

TEST(DenReader, ReadsBothByteOrders) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 50);
    for (bool swap : {false, true}) {
        write_file(dir / "v.den", den_file(odd_dims, sample_bytes(v), swap));
        const auto back = read_den(dir / "v.den");
        EXPECT_EQ(back, v) << swap;
        EXPECT_EQ(back.spacing(), (Vec3{1, 1, 1}));
        EXPECT_EQ(load_volume((dir / "v.den").string()), v);
    }
}

TEST(DenReader, RefusesTruncatedDensities) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 51);
    Bytes file = den_file(odd_dims, sample_bytes(v));
    file.resize(file.size() - 5);
    write_file(dir / "short.den", file);
    EXPECT_EQ(format_error_of([&] { read_den(dir / "short.den"); }),
              (dir / "short.den").string() +
                  ": truncated: 100 bytes of densities, the header claims 105 (map_length)");
    file.resize(30);
    write_file(dir / "tiny.den", file);
    EXPECT_EQ(format_error_of([&] { read_den(dir / "tiny.den"); }),
              (dir / "tiny.den").string() +
                  ": truncated: 30 bytes is shorter than the 62-byte .den header (header)");
}

TEST(DenReader, RefusesAMapLengthThatIsNotTheProductOfTheSides) {
    TempDir dir;
    write_file(dir / "len.den", den_file(odd_dims, Bytes(200, 1), false, 200));
    EXPECT_EQ(format_error_of([&] { read_den(dir / "len.den"); }),
              (dir / "len.den").string() +
                  ": map_length 200 is not the product of map_len 7x5x3 (map_length)");
}

TEST(DenReader, RefusesABadVersionAndHugeOrNegativeSides) {
    TempDir dir;
    write_file(dir / "ver.den", den_file(odd_dims, Bytes(105, 1), false, -1, 7));
    EXPECT_EQ(format_error_of([&] { read_den(dir / "ver.den"); }),
              (dir / "ver.den").string() +
                  ": not a VolPack .den file: map_version is 7, expected 1 (map_version)");
    write_file(dir / "big.den", den_file({32767, 32767, 32767}, {}, false, 1));
    EXPECT_EQ(format_error_of([&] { read_den(dir / "big.den"); }),
              (dir / "big.den").string() + " (map_len): dimension x = 32767 is outside [1, 16384]");
    write_file(dir / "neg.den", den_file({7, -5, 3}, {}, true, 1));
    EXPECT_EQ(format_error_of([&] { read_den(dir / "neg.den"); }),
              (dir / "neg.den").string() + " (map_len): dimension y = -5 is outside [1, 16384]");
}

// ---------------------------------------------------------------------------------------------
// Raw + JSON sidecar

void write_sidecar(const std::filesystem::path& path, const nlohmann::json& j) {
    write_text(path, j.dump());
}

TEST(RawReader, ReadsEveryTypeInBothByteOrdersWithOffset) {
    TempDir dir;
    std::uint32_t seed = 60;
    for (auto type : all_types) {
        const auto v = random_volume(odd_dims, type, seed++);
        for (bool big : {false, true}) {
            Bytes file(13, 0xEE);  // a 13-byte preamble to skip
            append(file, big ? swapped_sample_bytes(v) : sample_bytes(v));
            write_file(dir / "v.raw", file);
            write_sidecar(dir / "v.raw.json", {{"dims", {7, 5, 3}},
                                               {"type", std::string(to_string(type))},
                                               {"spacing", {0.5, 1.5, 2}},
                                               {"endianness", big ? "big" : "little"},
                                               {"offset", 13}});
            const auto back = read_raw(dir / "v.raw");
            EXPECT_EQ(back, v) << to_string(type) << " big " << big;
            EXPECT_EQ(back.spacing(), (Vec3{0.5, 1.5, 2}));
            EXPECT_EQ(back.affine(), Affine::from_spacing({0.5, 1.5, 2}));
        }
    }
}

TEST(RawReader, FindsNameDotJsonAndAppliesDefaults) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u16, 70);
    write_file(dir / "w.raw", sample_bytes(v));
    write_sidecar(dir / "w.json", {{"dims", {7, 5, 3}}, {"type", "uint16"}});
    const auto back = load_volume((dir / "w.raw").string());
    EXPECT_EQ(back, v);
    EXPECT_EQ(back.spacing(), (Vec3{1, 1, 1}));
}

TEST(RawReader, RefusesAMissingSidecar) {
    TempDir dir;
    write_file(dir / "lone.raw", Bytes(10));
    EXPECT_NE(format_error_of([&] { read_raw(dir / "lone.raw"); }).find(": no JSON sidecar"),
              std::string::npos);
}

TEST(RawReader, RefusesBadSidecarsNamingTheFileAndKey) {
    TempDir dir;
    write_file(dir / "v.raw", Bytes(105 * 4));
    const std::string sidecar = (dir / "v.raw.json").string();
    struct Case {
        nlohmann::json json;
        std::string message;
    };
    const std::vector<Case> cases = {
        {{{"type", "u8"}}, sidecar + ": missing required key (dims)"},
        {{{"dims", {7, 5, 3}}}, sidecar + ": missing required key (type)"},
        {{{"dims", "7x5x3"}, {"type", "u8"}},
         sidecar + ": expected an array [nx, ny, nz], got \"7x5x3\" (dims)"},
        {{{"dims", {7, 5}}, {"type", "u8"}},
         sidecar + ": expected an array [nx, ny, nz], got [7,5] (dims)"},
        {{{"dims", {7, 5.5, 3}}, {"type", "u8"}},
         sidecar + ": expected an integer, got 5.5 (dims)"},
        {{{"dims", {7, 5, 3}}, {"type", 8}}, sidecar + ": expected a string, got 8 (type)"},
        {{{"dims", {7, 5, 3}}, {"type", "f64"}},
         sidecar + ": unsupported sample type 'f64', expected u8, u16, i16 or f32 (type)"},
        {{{"dims", {7, 5, 3}}, {"type", "u8"}, {"spacing", {1, 2}}},
         sidecar + ": expected an array of 3 numbers, got [1,2] (spacing)"},
        {{{"dims", {7, 5, 3}}, {"type", "u8"}, {"spacing", {1, 0, 2}}},
         sidecar + ": each spacing must be finite and > 0 (spacing)"},
        {{{"dims", {7, 5, 3}}, {"type", "u8"}, {"endianness", "middle"}},
         sidecar + ": expected \"little\" or \"big\", got \"middle\" (endianness)"},
        {{{"dims", {7, 5, 3}}, {"type", "u8"}, {"offset", -1}},
         sidecar + ": must be >= 0 (offset)"},
        {{{"dims", {7, 5, 3}}, {"type", "u8"}, {"offset", "4"}},
         sidecar + ": expected an integer, got \"4\" (offset)"},
        {{{"dims", {0, 5, 3}}, {"type", "u8"}},
         sidecar + " (dims): dimension x = 0 is outside [1, 16384]"},
        {{{"dims", {1 << 30, 1 << 30, 1 << 30}}, {"type", "f32"}},
         sidecar + " (dims): dimension x = 1073741824 is outside [1, 16384]"},
        {nlohmann::json::array({1, 2}), sidecar + ": expected a JSON object at the top"},
    };
    for (const auto& c : cases) {
        write_sidecar(dir / "v.raw.json", c.json);
        EXPECT_EQ(format_error_of([&] { read_raw(dir / "v.raw"); }), c.message) << c.json.dump();
    }
    write_text(dir / "v.raw.json", "{\"dims\": [7, 5, 3],");
    EXPECT_EQ(
        format_error_of([&] { read_raw(dir / "v.raw"); }).rfind(sidecar + ": not valid JSON", 0),
        0u);
}

TEST(RawReader, RefusesTruncatedDataAndOffsetsPastTheEnd) {
    TempDir dir;
    write_file(dir / "v.raw", Bytes(209));
    write_sidecar(dir / "v.raw.json", {{"dims", {7, 5, 3}}, {"type", "i16"}});
    EXPECT_EQ(
        format_error_of([&] { read_raw(dir / "v.raw"); }),
        (dir / "v.raw").string() +
            ": truncated: 209 bytes, the sidecar needs offset 0 + 210 bytes of samples (dims)");
    write_file(dir / "v.raw", Bytes(210));
    write_sidecar(dir / "v.raw.json", {{"dims", {7, 5, 3}}, {"type", "i16"}, {"offset", 1000}});
    EXPECT_NE(format_error_of([&] { read_raw(dir / "v.raw"); }).find(": truncated: "),
              std::string::npos);
    // Extra bytes after the samples are allowed.
    write_sidecar(dir / "v.raw.json", {{"dims", {7, 5, 2}}, {"type", "u16"}});
    EXPECT_EQ(read_raw(dir / "v.raw").dims(), (Dims3{7, 5, 2}));
}

// ---------------------------------------------------------------------------------------------
// Image stacks

OIIO::TypeDesc oiio_type(ScalarType t) {
    switch (t) {
        case ScalarType::u8:
            return OIIO::TypeDesc::UINT8;
        case ScalarType::u16:
            return OIIO::TypeDesc::UINT16;
        case ScalarType::i16:
            return OIIO::TypeDesc::INT16;
        case ScalarType::f32:
            return OIIO::TypeDesc::FLOAT;
    }
    return OIIO::TypeDesc::UNKNOWN;
}

/// Writes z-slice k of `v` as one image (row r = y, column c = x), with `channels` channels
/// (the extra ones constant).
void write_slice(const std::filesystem::path& path, const Volume& v, std::int64_t k,
                 int channels = 1) {
    const auto& d = v.dims();
    const std::size_t w = bytes_per_sample(v.type());
    const std::size_t plane = static_cast<std::size_t>(d[0] * d[1]) * w;
    Bytes pixels(plane * channels, 0x7F);
    const auto* src = reinterpret_cast<const unsigned char*>(v.bytes().data()) + k * plane;
    for (std::size_t i = 0; i < plane / w; ++i) {
        std::memcpy(pixels.data() + i * channels * w, src + i * w, w);
    }
    auto out = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(out) << OIIO::geterror();
    OIIO::ImageSpec spec(static_cast<int>(d[0]), static_cast<int>(d[1]), channels,
                         oiio_type(v.type()));
    if (channels == 2) {
        // Store gray as given: OIIO would otherwise treat it as premultiplied by alpha.
        spec.alpha_channel = 1;
        spec.attribute("oiio:UnassociatedAlpha", 1);
    }
    ASSERT_TRUE(out->open(path.string(), spec)) << out->geterror();
    ASSERT_TRUE(out->write_image(oiio_type(v.type()), pixels.data())) << out->geterror();
    ASSERT_TRUE(out->close());
}

void write_multipage_tiff(const std::filesystem::path& path, const Volume& v) {
    const auto& d = v.dims();
    auto out = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->supports("multiimage"));
    const OIIO::ImageSpec spec(static_cast<int>(d[0]), static_cast<int>(d[1]), 1,
                               oiio_type(v.type()));
    const std::size_t plane = static_cast<std::size_t>(d[0] * d[1]) * bytes_per_sample(v.type());
    for (std::int64_t k = 0; k < d[2]; ++k) {
        const auto mode = k == 0 ? OIIO::ImageOutput::Create : OIIO::ImageOutput::AppendSubimage;
        ASSERT_TRUE(out->open(path.string(), spec, mode)) << out->geterror();
        ASSERT_TRUE(out->write_image(oiio_type(v.type()), v.bytes().data() + k * plane))
            << out->geterror();
    }
    ASSERT_TRUE(out->close());
}

TEST(ImageStack, ReadsAMultiPageTiffOfEveryType) {
    TempDir dir;
    std::uint32_t seed = 80;
    for (auto type : all_types) {
        const auto v = random_volume(odd_dims, type, seed++);
        write_multipage_tiff(dir / "v.tif", v);
        const auto back = load_volume((dir / "v.tif").string());
        EXPECT_EQ(back, v) << to_string(type);
        EXPECT_EQ(back.type(), type);
    }
}

TEST(ImageStack, ReadsAFolderOfPngSlicesInNaturalOrder) {
    TempDir dir;
    for (auto type : {ScalarType::u8, ScalarType::u16}) {
        const auto v = random_volume({7, 5, 12}, type, 90);
        const auto folder = dir / ("png-" + std::string(to_string(type)));
        std::filesystem::create_directory(folder);
        // slice2 must come before slice10; a non-image file is ignored.
        for (std::int64_t k = 0; k < 12; ++k) {
            write_slice(folder / ("slice" + std::to_string(k) + ".png"), v, k);
        }
        write_text(folder / "notes.txt", "not a slice");
        const auto back = load_volume(folder.string());
        EXPECT_EQ(back, v) << to_string(type);
        // Row r, column c of slice k is voxel (c, r, k).
        EXPECT_EQ(back.value_at(6, 0, 10), v.value_at(6, 0, 10));
        EXPECT_EQ(dataset_name(folder), folder.filename().string());
    }
}

TEST(ImageStack, TakesTheGrayChannelOfGrayPlusAlpha) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 91);
    const char* names[] = {"s0.png", "s1.png", "s2.png"};
    for (std::int64_t k = 0; k < 3; ++k) write_slice(dir / names[k], v, k, 2);
    EXPECT_EQ(read_image_stack(dir.path()), v);
}

TEST(ImageStack, RefusesColourSlices) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 92);
    write_slice(dir / "s0.png", v, 0, 3);
    EXPECT_EQ(format_error_of([&] { read_image_stack(dir.path()); }),
              (dir / "s0.png").string() +
                  ": 3 channels, expected one gray channel (or gray + alpha) (channels)");
}

TEST(ImageStack, RefusesSlicesOfDifferingSize) {
    TempDir dir;
    write_slice(dir / "a1.png", random_volume(odd_dims, ScalarType::u8, 93), 0);
    write_slice(dir / "a2.png", random_volume({6, 5, 1}, ScalarType::u8, 94), 0);
    EXPECT_EQ(format_error_of([&] { read_image_stack(dir.path()); }),
              (dir / "a2.png").string() + ": slice is 6x5 but " + (dir / "a1.png").string() +
                  " is 7x5 (size)");
}

TEST(ImageStack, RefusesSlicesOfDifferingFormat) {
    TempDir dir;
    write_slice(dir / "a1.png", random_volume(odd_dims, ScalarType::u8, 95), 0);
    write_slice(dir / "a2.png", random_volume(odd_dims, ScalarType::u16, 96), 0);
    EXPECT_NE(format_error_of([&] { read_image_stack(dir.path()); }).find("(format)"),
              std::string::npos);
}

TEST(ImageStack, RefusesAFolderWithNoImages) {
    TempDir dir;
    EXPECT_NE(
        format_error_of([&] { read_image_stack(dir.path()); }).find(": no image slices found"),
        std::string::npos);
    write_text(dir / "readme.txt", "no images here");
    EXPECT_NE(
        format_error_of([&] { load_volume(dir.path().string()); }).find(": no image slices found"),
        std::string::npos);
}

/// A folder of 3 PNG slices of `v` (7x5x3) and, when `sidecar` is not empty, its volume.json.
void write_png_folder(const std::filesystem::path& folder, const Volume& v,
                      const std::string& sidecar) {
    std::filesystem::create_directories(folder);
    for (std::int64_t k = 0; k < v.dims()[2]; ++k) {
        write_slice(folder / ("s" + std::to_string(k) + ".png"), v, k);
    }
    if (!sidecar.empty()) write_text(folder / "volume.json", sidecar);
}

TEST(ImageStack, TakesSpacingAndOriginFromVolumeJson) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 97);
    write_png_folder(dir / "a", v, R"({"spacing": [0.5, 0.75, 2.5], "origin": [-10, 20, 3]})");
    const auto back = load_volume((dir / "a").string());
    EXPECT_EQ(back.spacing(), (Vec3{0.5, 0.75, 2.5}));
    EXPECT_EQ(back.affine().apply({2, 4, 1}), (Vec3{-9, 23, 5.5}));
    EXPECT_EQ(back.value_at(6, 4, 2), v.value_at(6, 4, 2));

    // Spacing alone: the origin stays at voxel 0.
    write_png_folder(dir / "b", v, R"({"spacing": [2, 3, 4]})");
    EXPECT_EQ(load_volume((dir / "b").string()).affine(), Affine::from_spacing({2, 3, 4}));
    // No sidecar: spacing 1, as before.
    write_png_folder(dir / "c", v, "");
    EXPECT_EQ(load_volume((dir / "c").string()).spacing(), (Vec3{1, 1, 1}));
}

TEST(ImageStack, TakesAFullAffineFromVolumeJson) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 98);
    // x along -y, y along +x at 2 mm, z at 3 mm: the spacing is the columns' lengths.
    write_png_folder(dir / "a", v, R"({"affine": [[0, 2, 0, 5], [-1, 0, 0, 6], [0, 0, 3, 7]]})");
    const auto back = load_volume((dir / "a").string());
    EXPECT_EQ(back.spacing(), (Vec3{1, 2, 3}));
    EXPECT_EQ(back.affine().apply({1, 1, 1}), (Vec3{7, 5, 10}));
    // With a spacing that agrees it is accepted; one that does not is refused.
    write_png_folder(
        dir / "b", v,
        R"({"spacing": [1, 2, 3], "affine": [[0, 2, 0, 5], [-1, 0, 0, 6], [0, 0, 3, 7]]})");
    EXPECT_EQ(load_volume((dir / "b").string()).affine(), back.affine());
    write_png_folder(
        dir / "c", v,
        R"({"spacing": [1, 1, 3], "affine": [[0, 2, 0, 5], [-1, 0, 0, 6], [0, 0, 3, 7]]})");
    EXPECT_NE(format_error_of([&] {
                  load_volume((dir / "c").string());
              }).find("disagrees with the affine's column length 2.000000 (spacing)"),
              std::string::npos);
}

TEST(ImageStack, RefusesABadVolumeJsonNamingTheFileAndKey) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 99);
    const auto error = [&](const std::string& name, const std::string& sidecar) {
        write_png_folder(dir / name, v, sidecar);
        return format_error_of([&] { load_volume((dir / name).string()); });
    };
    const auto json_of = [&](const std::string& name) {
        return (dir / name / "volume.json").string();
    };
    EXPECT_EQ(error("a", R"({"spacing": [1, 0, 1]})"),
              json_of("a") + ": each spacing must be > 0 (spacing)");
    EXPECT_EQ(error("b", R"({"spacing": [1, 1]})"),
              json_of("b") + ": expected an array of 3 finite numbers, got [1,1] (spacing)");
    EXPECT_EQ(
        error("c", R"({"spacings": [1, 1, 1]})"),
        json_of("c") + ": unknown key, expected \"spacing\", \"origin\" or \"affine\" (spacings)");
    EXPECT_EQ(
        error("d",
              R"({"origin": [0, 0, 0], "affine": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]})"),
        json_of("d") + ": give either \"affine\" or \"origin\", not both (origin)");
    EXPECT_EQ(error("e", R"({"affine": [[1, 0, 0, 0], [0, 1, 0, 0]]})")
                  .find(json_of("e") + ": expected 3 rows of 4 finite numbers"),
              0u);
    EXPECT_EQ(error("f", R"({"affine": [[1, 0, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0]]})"),
              json_of("f") + ": the matrix is singular (affine)");
    EXPECT_EQ(error("g", "[1, 2]"), json_of("g") + ": expected a JSON object at the top");
    EXPECT_EQ(error("h", "{spacing").find(json_of("h") + ": not valid JSON"), 0u);
}

TEST(ImageStack, FolderDiscoveryByContent) {
    TempDir dir;
    write_png_folder(dir / "a", random_volume(odd_dims, ScalarType::u8, 100), "");
    EXPECT_TRUE(looks_like_volume_folder(dir / "a"));
    std::filesystem::create_directory(dir / "empty");
    write_text(dir / "empty" / "readme.txt", "nothing");
    EXPECT_FALSE(looks_like_volume_folder(dir / "empty"));
    EXPECT_FALSE(looks_like_volume_folder(dir / "a" / "s0.png"));
    // DICOM by its magic, whatever the name.
    std::filesystem::create_directory(dir / "dicom");
    write_text(dir / "dicom" / "IM0001", std::string(128, '\0') + "DICM" + std::string(8, 'x'));
    EXPECT_TRUE(is_dicom_file(dir / "dicom" / "IM0001"));
    EXPECT_TRUE(looks_like_volume_folder(dir / "dicom"));
    EXPECT_TRUE(looks_like_volume("head.mha"));
    EXPECT_TRUE(looks_like_volume("head.MHD"));
    EXPECT_EQ(dataset_name("head.mhd"), "head");
}

TEST(ImageStack, RefusesAnUnreadableImage) {
    TempDir dir;
    write_text(dir / "broken.png", "this is not a png");
    EXPECT_EQ(format_error_of([&] {
                  read_image_stack(dir.path());
              }).rfind((dir / "broken.png").string() + ": cannot read the image: ", 0),
              0u);
}

// ---------------------------------------------------------------------------------------------
// Slice images

/// The gray pixels of an 8-bit image and its width.
std::pair<std::vector<std::uint8_t>, int> read_gray(const std::filesystem::path& path) {
    auto in = OIIO::ImageInput::open(path.string());
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in) return {};
    const auto& spec = in->spec();
    EXPECT_EQ(spec.nchannels, 1);
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(spec.width * spec.height));
    EXPECT_TRUE(in->read_image(0, 0, 0, 1, OIIO::TypeDesc::UINT8, pixels.data()));
    return {pixels, spec.width};
}

TEST(WriteSliceImage, WritesU8AsItIsWithPlusYUp) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 100);
    write_slice_image(v, 2, 1, dir / "z.png");
    const auto [pixels, width] = read_gray(dir / "z.png");
    ASSERT_EQ(width, 7);
    ASSERT_EQ(pixels.size(), 35u);
    for (int r = 0; r < 5; ++r) {
        for (int c = 0; c < 7; ++c) EXPECT_EQ(pixels[r * 7 + c], v.value_at(c, 4 - r, 1));
    }
}

TEST(WriteSliceImage, CutsAlongXAndYWithPlusZUp) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 101);
    write_slice_image(v, 0, 6, dir / "x.png");  // a y-z image, 5 wide, 3 high
    auto [px, wx] = read_gray(dir / "x.png");
    ASSERT_EQ(wx, 5);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 5; ++c) EXPECT_EQ(px[r * 5 + c], v.value_at(6, c, 2 - r));
    }
    write_slice_image(v, 1, 0, dir / "y.png");  // an x-z image, 7 wide, 3 high
    auto [py, wy] = read_gray(dir / "y.png");
    ASSERT_EQ(wy, 7);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 7; ++c) EXPECT_EQ(py[r * 7 + c], v.value_at(c, 0, 2 - r));
    }
}

TEST(WriteSliceImage, MapsOtherTypesLinearlyFromTheWindow) {
    TempDir dir;
    Volume v({3, 1, 1}, ScalarType::i16);
    auto s = v.samples<std::int16_t>();
    s[0] = -100;
    s[1] = 0;
    s[2] = 300;
    write_slice_image(v, 2, 0, dir / "w.png", -100, 100);
    EXPECT_EQ(read_gray(dir / "w.png").first, (std::vector<std::uint8_t>{0, 128, 255}));
    // No window: the volume's own range, -100..300.
    write_slice_image(v, 2, 0, dir / "r.png");
    EXPECT_EQ(read_gray(dir / "r.png").first, (std::vector<std::uint8_t>{0, 64, 255}));
}

TEST(WriteSliceImage, RefusesAnAxisOrIndexOutOfRange) {
    TempDir dir;
    const auto v = random_volume(odd_dims, ScalarType::u8, 102);
    EXPECT_THROW(write_slice_image(v, 3, 0, dir / "a.png"), UsageError);
    EXPECT_THROW(write_slice_image(v, 2, 3, dir / "a.png"), UsageError);
    EXPECT_THROW(write_slice_image(v, 0, -1, dir / "a.png"), UsageError);
}

}  // namespace
}  // namespace fovea::common
