#pragma once
// Image: a linear RGB float image, row 0 at the top, pixels interleaved r, g, b. What every
// renderer produces; client/io writes it (PNG 8-bit, EXR float).

#include <cstdint>
#include <vector>

#include "common/util/large_buffer.hpp"

namespace fovea::client {

/// A linear RGB float image, row 0 at the top; plain data, compared value by value.
struct Image {
    int width = 0;
    int height = 0;
    /// 3 · width · height, linear, composite over the background (a 512² image is 3 MiB:
    /// populated in huge pages, see large_buffer.hpp).
    common::LargeVector<float> rgb;

    Image() = default;
    Image(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(3) * w * h, 0.f) {}
    /// w × h black, in the buffer it already has where that is large enough.
    void reset(int w, int h) {
        width = w;
        height = h;
        rgb.assign(static_cast<std::size_t>(3) * w * h, 0.f);
    }
    float* pixel(int x, int y) {
        return rgb.data() + 3 * (static_cast<std::size_t>(y) * width + x);
    }
    const float* pixel(int x, int y) const {
        return rgb.data() + 3 * (static_cast<std::size_t>(y) * width + x);
    }
    bool operator==(const Image&) const = default;
};

/// 8-bit quantisation used for PNG output: round(clamp(v, 0, 1) · 255), no gamma.
std::vector<std::uint8_t> to_rgb8(const Image& image);
/// The other way: 8-bit RGB (row 0 on top, 3 · w · h bytes) as v / 255, which to_rgb8 gives
/// back exactly (screenshots of a window or a canvas go out through the image writers).
Image from_rgb8(int width, int height, const std::vector<std::uint8_t>& rgb);

}  // namespace fovea::client
