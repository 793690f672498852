#pragma once
// The client's pictures as image files, through the image module (common/image: OpenImageIO,
// loaded when the first picture is written).

#include <filesystem>

#include "client/render/image.hpp"

namespace fovea::client {

/// Writes by extension: .png (8-bit RGB, to_rgb8, no gamma: the values are linear), .exr
/// (32-bit float RGB), or anything else OpenImageIO writes (8-bit). Throws common::FormatError
/// naming the file on failure.
void write_image(const Image& image, const std::filesystem::path& path);
/// Reads an image back as linear floats in [0, 1] (8-bit files divided by 255), first three
/// channels (gray files are replicated). Throws common::FormatError naming the file.
Image read_image(const std::filesystem::path& path);

}  // namespace fovea::client
