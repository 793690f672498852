#include "client/io/image_io.hpp"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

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

    const std::string name = path.string();
    auto out = OIIO::ImageOutput::create(name);
    if (!out) fail(path, "cannot write an image of this type", OIIO::geterror());

    // EXR keeps the renderer's floats exactly; every other format gets the same 8-bit
    // quantisation as PNG, with no gamma, so the bytes are the linear values.
    const bool as_float = lower_extension(path) == ".exr";
    const OIIO::ImageSpec spec(image.width, image.height, 3,
                               as_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    if (!out->open(name, spec)) fail(path, "cannot open the image for writing", out->geterror());
    bool written = false;
    if (as_float) {
        written = out->write_image(OIIO::TypeDesc::FLOAT, image.rgb.data());
    } else {
        const auto bytes = to_rgb8(image);
        written = out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    }
    if (!written) {
        const std::string error = out->geterror();
        out->close();
        fail(path, "cannot write the image", error);
    }
    if (!out->close()) fail(path, "cannot finish writing the image", out->geterror());
}

Image read_image(const std::filesystem::path& path) {
    const std::string name = path.string();
    auto in = OIIO::ImageInput::open(name);
    if (!in) fail(path, "cannot read the image", OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    const int channels = spec.nchannels;
    if (spec.width <= 0 || spec.height <= 0 || channels <= 0) {
        fail(path, "the image has no pixels", "");
    }

    // 8-bit files are read as bytes and divided by 255 here: OIIO's own conversion multiplies
    // by 1/255, which differs in the last bit for some levels, and a PNG written from v must
    // read back as exactly to_rgb8(v) / 255. Other formats convert to float in OIIO.
    const std::size_t count = static_cast<std::size_t>(spec.width) * spec.height;
    std::vector<float> pixels(count * channels);
    if (spec.format == OIIO::TypeDesc::UINT8) {
        std::vector<std::uint8_t> bytes(pixels.size());
        if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, bytes.data())) {
            fail(path, "cannot read the image's pixels", in->geterror());
        }
        for (std::size_t i = 0; i < bytes.size(); ++i) {
            pixels[i] = static_cast<float>(bytes[i]) / 255.f;
        }
    } else if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, pixels.data())) {
        fail(path, "cannot read the image's pixels", in->geterror());
    }
    in->close();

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
