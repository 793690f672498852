#include "client/render/image.hpp"

#include "common/util/errors.hpp"

namespace fovea::client {

std::vector<std::uint8_t> to_rgb8(const Image& image) {
    FOVEA_CHECK(image.width >= 0 && image.height >= 0);
    FOVEA_CHECK(image.rgb.size() == static_cast<std::size_t>(3) * image.width * image.height);
    std::vector<std::uint8_t> bytes(image.rgb.size());
    for (std::size_t i = 0; i < bytes.size(); ++i) {
        const float v = image.rgb[i];
        // Written so that NaN fails the first test and lands on 0 instead of an undefined cast.
        if (!(v > 0.f)) {
            bytes[i] = 0;
        } else if (v >= 1.f) {
            bytes[i] = 255;
        } else {
            bytes[i] = static_cast<std::uint8_t>(v * 255.f + 0.5f);
        }
    }
    return bytes;
}

Image from_rgb8(int width, int height, const std::vector<std::uint8_t>& rgb) {
    Image image(width, height);
    FOVEA_CHECK(rgb.size() == image.rgb.size());
    for (std::size_t i = 0; i < rgb.size(); ++i) image.rgb[i] = float(rgb[i]) / 255.f;
    return image;
}

}  // namespace fovea::client
