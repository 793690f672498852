// Images: 8-bit quantisation and files through OpenImageIO (PNG 8-bit, EXR float).

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "client/io/image_io.hpp"
#include "client/render/image.hpp"
#include "common/util/errors.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

std::string format_error(auto&& f) {
    try {
        f();
    } catch (const common::FormatError& e) {
        return e.what();
    }
    return "no error";
}

/// A gradient that crosses every 8-bit level and runs past both ends of [0, 1].
Image gradient(int w, int h) {
    Image image(w, h);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            float* p = image.pixel(x, y);
            p[0] = -0.1f + 1.2f * static_cast<float>(x) / static_cast<float>(w - 1);
            p[1] = static_cast<float>(y) / static_cast<float>(h - 1);
            p[2] = 0.5f * (p[0] + p[1]);
        }
    }
    return image;
}

std::vector<char> file_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Image, ToRgb8RoundsToNearestAndClamps) {
    Image image(4, 2);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    image.rgb = {-1.f,
                 0.f,
                 0.4f / 255,
                 0.6f / 255,
                 0.5f,
                 1.f - 0.4f / 255,
                 1.f - 0.6f / 255,
                 1.f,
                 2.f,
                 nan,
                 inf,
                 -inf,
                 100.f / 255,
                 100.4f / 255,
                 100.6f / 255,
                 0.25f,
                 0.75f,
                 1e-30f,
                 0.999f,
                 3e38f,
                 -3e38f,
                 64.f / 255,
                 128.f / 255,
                 254.6f / 255};
    const std::vector<std::uint8_t> expected = {0,   0, 0,   1,   128, 255, 254, 255,
                                                255, 0, 255, 0,   100, 100, 101, 64,
                                                191, 0, 255, 255, 0,   64,  128, 255};
    EXPECT_EQ(to_rgb8(image), expected);
}

TEST(Image, ToRgb8OfAnEmptyImageIsEmpty) { EXPECT_TRUE(to_rgb8(Image()).empty()); }

TEST(ImageIo, PngRoundTripIsExactAfterQuantisation) {
    test::TempDir dir;
    const Image image = gradient(300, 7);
    const auto path = dir / "gradient.png";
    write_image(image, path);
    const Image back = read_image(path);
    ASSERT_EQ(back.width, image.width);
    ASSERT_EQ(back.height, image.height);
    const auto bytes = to_rgb8(image);
    ASSERT_EQ(back.rgb.size(), bytes.size());
    for (std::size_t i = 0; i < bytes.size(); ++i) {
        ASSERT_EQ(back.rgb[i], static_cast<float>(bytes[i]) / 255.f) << i;
    }
}

TEST(ImageIo, PngIsEightBitRgbWithTheQuantisedBytes) {
    test::TempDir dir;
    const Image image = gradient(16, 9);
    const auto path = dir / "g.png";
    write_image(image, path);
    auto in = OIIO::ImageInput::open(path.string());
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
    EXPECT_EQ(in->spec().nchannels, 3);
    std::vector<std::uint8_t> raw(3 * 16 * 9);
    ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, raw.data()));
    EXPECT_EQ(raw, to_rgb8(image));
}

TEST(ImageIo, TheSameImageGivesTheSamePngBytes) {
    test::TempDir dir;
    const Image image = gradient(64, 32);
    write_image(image, dir / "a.png");
    write_image(image, dir / "b.png");
    EXPECT_EQ(file_bytes(dir / "a.png"), file_bytes(dir / "b.png"));
}

TEST(ImageIo, ExrRoundTripKeepsFloatsExactly) {
    test::TempDir dir;
    Image image(33, 17);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> dist(-2.f, 5.f);
    for (auto& v : image.rgb) v = dist(rng);
    image.rgb[0] = 0.f;
    image.rgb[1] = 1e-20f;
    image.rgb[2] = 12345.678f;
    const auto path = dir / "float.exr";
    write_image(image, path);
    EXPECT_EQ(read_image(path), image);
}

TEST(ImageIo, AGrayFileIsReadWithTheChannelReplicated) {
    test::TempDir dir;
    const auto path = dir / "gray.png";
    {
        auto out = OIIO::ImageOutput::create(path.string());
        ASSERT_TRUE(out);
        const OIIO::ImageSpec spec(3, 1, 1, OIIO::TypeDesc::UINT8);
        ASSERT_TRUE(out->open(path.string(), spec));
        const std::uint8_t values[] = {0, 51, 255};
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, values));
        ASSERT_TRUE(out->close());
    }
    const Image image = read_image(path);
    ASSERT_EQ(image.width, 3);
    ASSERT_EQ(image.height, 1);
    const common::LargeVector<float> expected = {0, 0, 0, 0.2f, 0.2f, 0.2f, 1, 1, 1};
    EXPECT_EQ(image.rgb, expected);
}

TEST(ImageIo, WritingIntoAMissingFolderNamesTheFile) {
    test::TempDir dir;
    const auto path = dir / "no-such-folder" / "x.png";
    const auto message = format_error([&] { write_image(gradient(4, 4), path); });
    EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
}

TEST(ImageIo, APngIsWrittenWholeOrNotAtAll) {
    test::TempDir dir;
    const auto path = dir / "x.png";
    write_image(gradient(33, 17), path);
    EXPECT_EQ(read_image(path).width, 33);
    EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
    // Over a folder of the same name the rename fails: the message names the file and the
    // partial file is gone.
    std::filesystem::create_directories(dir / "taken.png" / "inside");
    const auto message = format_error([&] { write_image(gradient(4, 4), dir / "taken.png"); });
    EXPECT_EQ(message.rfind((dir / "taken.png").string() + ": cannot write the image: ", 0), 0u)
        << message;
    EXPECT_FALSE(std::filesystem::exists((dir / "taken.png").string() + ".partial"));
}

TEST(ImageIo, WritingAnUnknownFormatNamesTheFile) {
    test::TempDir dir;
    const auto path = dir / "x.not-an-image-format";
    const auto message = format_error([&] { write_image(gradient(4, 4), path); });
    EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
}

TEST(ImageIo, RefusesToWriteAnEmptyImage) {
    test::TempDir dir;
    const auto path = dir / "empty.png";
    const auto message = format_error([&] { write_image(Image(), path); });
    EXPECT_EQ(message.rfind(path.string() + ": cannot write an empty image", 0), 0u) << message;
}

TEST(ImageIo, ReadingAMissingOrBrokenFileNamesTheFile) {
    test::TempDir dir;
    const auto missing = dir / "missing.png";
    auto message = format_error([&] { read_image(missing); });
    EXPECT_EQ(message.rfind(missing.string() + ": ", 0), 0u) << message;

    const auto broken = dir / "broken.png";
    std::ofstream(broken, std::ios::binary) << "this is not a PNG";
    message = format_error([&] { read_image(broken); });
    EXPECT_EQ(message.rfind(broken.string() + ": ", 0), 0u) << message;
}

}  // namespace
}  // namespace fovea::client
