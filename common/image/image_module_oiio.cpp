// The image module: ImageCodec over OpenImageIO, built as libfovea_image_oiio.so and loaded by
// image_codec() on first use (see image_codec.hpp for why). The only file that includes
// OpenImageIO; it links nothing of fovea's, so it can be loaded into any fovea program.
#include <OpenImageIO/imageio.h>

#include <memory>
#include <string>
#include <vector>

#include "common/image/image_codec.hpp"

namespace {

using fovea::common::ImageHeader;
using fovea::common::PixelType;

PixelType pixel_type_of(OIIO::TypeDesc format) {
    switch (format.basetype) {
        case OIIO::TypeDesc::UINT8:
            return PixelType::u8;
        case OIIO::TypeDesc::UINT16:
            return PixelType::u16;
        case OIIO::TypeDesc::INT16:
            return PixelType::i16;
        case OIIO::TypeDesc::FLOAT:
            return PixelType::f32;
        default:
            return PixelType::other;
    }
}

OIIO::TypeDesc oiio_type_of(PixelType type) {
    switch (type) {
        case PixelType::u8:
            return OIIO::TypeDesc::UINT8;
        case PixelType::u16:
            return OIIO::TypeDesc::UINT16;
        case PixelType::i16:
            return OIIO::TypeDesc::INT16;
        case PixelType::f32:
            return OIIO::TypeDesc::FLOAT;
        case PixelType::other:
            break;
    }
    return OIIO::TypeDesc::UNKNOWN;
}

std::string with_detail(const std::string& what, const std::string& detail) {
    return detail.empty() ? what : what + ": " + detail;
}

std::unique_ptr<OIIO::ImageInput> open_input(const std::string& path, std::string& error) {
    // Keep the gray channel as stored: with alpha present, OIIO would otherwise premultiply.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) error = with_detail("cannot read the image", OIIO::geterror());
    return in;
}

class OiioCodec final : public fovea::common::ImageCodec {
  public:
    std::string write(const std::string& path, int width, int height, int channels,
                      PixelType type, const void* pixels) const override {
        auto out = OIIO::ImageOutput::create(path);
        if (!out) return with_detail("cannot write an image of this type", OIIO::geterror());
        const OIIO::ImageSpec spec(width, height, channels, oiio_type_of(type));
        if (!out->open(path, spec)) {
            return with_detail("cannot open the image for writing", out->geterror());
        }
        if (!out->write_image(oiio_type_of(type), pixels)) {
            const std::string error = out->geterror();
            out->close();
            return with_detail("cannot write the image", error);
        }
        if (!out->close()) return with_detail("cannot finish writing the image", out->geterror());
        return "";
    }

    std::string read_headers(const std::string& path, std::size_t max_pages,
                             std::vector<ImageHeader>& headers) const override {
        std::string error;
        auto in = open_input(path, error);
        if (!in) return error;
        OIIO::ImageSpec spec;
        for (int page = 0; headers.size() < max_pages && in->seek_subimage(page, 0, spec); ++page) {
            const OIIO::TypeDesc format = spec.channelformat(0);
            headers.push_back({spec.width, spec.height, spec.depth, spec.nchannels,
                               spec.alpha_channel, pixel_type_of(format), format.c_str()});
        }
        in->close();
        return "";
    }

    std::string read_pixels(const std::string& path, int first, int count, int channels,
                            PixelType type, void* out) const override {
        std::string error;
        auto in = open_input(path, error);
        if (!in) return error;
        auto* dest = static_cast<unsigned char*>(out);
        for (int page = first; page < first + count; ++page) {
            if (!in->read_image(page, 0, 0, channels, oiio_type_of(type), dest)) {
                const std::string what = count > 1 ? "page " + std::to_string(page) +
                                                         ": cannot read the pixels"
                                                   : "cannot read the pixels";
                return with_detail(what, in->geterror());
            }
            const OIIO::ImageSpec& spec = in->spec();
            dest += std::size_t(spec.width) * spec.height * channels * oiio_type_of(type).size();
        }
        in->close();
        return "";
    }
};

}  // namespace

extern "C" const fovea::common::ImageCodec* fovea_image_codec_v1() {
    static const OiioCodec codec;
    return &codec;
}
