#pragma once
// PNG files written with libpng directly: the client's frames, on the path from a stream to
// the first picture on disk. The other image formats go through the image module
// (common/image), whose OpenImageIO takes a few hundred milliseconds to load — longer than a
// whole first frame should take.

#include <cstdint>
#include <filesystem>
#include <span>

namespace fovea::client {

/// Writes width × height 8-bit RGB pixels (row 0 at the top) to `path` as a PNG, through a
/// temporary file renamed into place, so no reader ever sees half a picture. Fast compression:
/// frames are written while the stream goes on. Throws common::FormatError naming the file.
void write_png_rgb8(const std::filesystem::path& path, int width, int height,
                    std::span<const std::uint8_t> rgb);

}  // namespace fovea::client
