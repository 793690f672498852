#include "client/io/image_io.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "client/io/png_file.hpp"
#include "common/image/image_codec.hpp"
#include "common/util/errors.hpp"

namespace fovea::client {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what,
                       const std::string& detail) {
    std::string message = path.string() + ": " + what;
    if (!detail.empty()) message += ": " + detail;
    throw common::FormatError(message);
}

std::string lower_extension(const std::filesystem::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

}  // namespace

void write_image(const Image& image, const std::filesystem::path& path) {
    if (image.width <= 0 || image.height <= 0) {
        fail(path, "cannot write an empty image",
             std::to_string(image.width) + "x" + std::to_string(image.height));
    }
    FOVEA_CHECK(image.rgb.size() == static_cast<std::size_t>(3) * image.width * image.height);

    // EXR keeps the renderer's floats exactly; every other format gets the same 8-bit
    // quantisation as PNG, with no gamma, so the bytes are the linear values.
    std::string error;
    const std::string extension = lower_extension(path);
    if (extension == ".png") {
        write_png_rgb8(path, image.width, image.height, to_rgb8(image));
        return;
    }
    const auto& codec = common::image_codec();
    if (extension == ".exr") {
        error = codec.write(path.string(), image.width, image.height, 3, common::PixelType::f32,
                            image.rgb.data());
    } else {
        const auto bytes = to_rgb8(image);
        error = codec.write(path.string(), image.width, image.height, 3, common::PixelType::u8,
                            bytes.data());
    }
    if (!error.empty()) throw common::FormatError(path.string() + ": " + error);
}

Image read_image(const std::filesystem::path& path) {
    const std::string name = path.string();
    const auto& codec = common::image_codec();
    std::vector<common::ImageHeader> pages;
    if (const std::string error = codec.read_headers(name, 1, pages); !error.empty()) {
        throw common::FormatError(name + ": " + error);
    }
    if (pages.empty() || pages[0].width <= 0 || pages[0].height <= 0 || pages[0].channels <= 0) {
        fail(path, "the image has no pixels", "");
    }
    const common::ImageHeader& spec = pages[0];
    const int channels = spec.channels;

    // 8-bit files are read as bytes and divided by 255 here: OIIO's own conversion multiplies
    // by 1/255, which differs in the last bit for some levels, and a PNG written from v must
    // read back as exactly to_rgb8(v) / 255. Other formats convert to float in OIIO.
    const std::size_t count = static_cast<std::size_t>(spec.width) * spec.height;
    std::vector<float> pixels(count * channels);
    std::string error;
    if (spec.type == common::PixelType::u8) {
        std::vector<std::uint8_t> bytes(pixels.size());
        error = codec.read_pixels(name, 0, 1, channels, common::PixelType::u8, bytes.data());
        for (std::size_t i = 0; i < bytes.size(); ++i) {
            pixels[i] = static_cast<float>(bytes[i]) / 255.f;
        }
    } else {
        error = codec.read_pixels(name, 0, 1, channels, common::PixelType::f32, pixels.data());
    }
    if (!error.empty()) throw common::FormatError(name + ": " + error);

    Image image(spec.width, spec.height);
    for (std::size_t p = 0; p < count; ++p) {
        const float* src = pixels.data() + p * channels;
        float* dst = image.rgb.data() + 3 * p;
        // Fewer than three channels (gray, gray + alpha): the first is replicated.
        for (int c = 0; c < 3; ++c) dst[c] = channels >= 3 ? src[c] : src[0];
    }
    return image;
}

}  // namespace fovea::client
