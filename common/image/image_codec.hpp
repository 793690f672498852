#pragma once
// Image files (PNG, TIFF, EXR, …) through OpenImageIO, which is loaded only when an image is
// first read or written.
//
// Why a loaded module: OpenImageIO brings about 245 shared libraries (GDCM, OpenCV, GDAL,
// OpenVDB, …). Linked into every program they cost each start about 0.2 s in the dynamic
// loader and 30 MB of heap that GDCM's dictionary builds before main(), also in runs that never
// touch an image file (a server, a client's connect-to-Hello). So the OpenImageIO code lives
// in a module (libfovea_image_oiio.so) that image_codec() opens on first use; nothing else in
// fovea includes OpenImageIO.
//
// The module's calls do not throw: each returns "" or the text of what went wrong, which the
// callers put into their FormatError next to the file's name.

#include <cstddef>
#include <string>
#include <vector>

namespace fovea::common {

enum class PixelType { u8, u16, i16, f32, other };

/// One image (or one page of a multi-page file) as its header describes it.
struct ImageHeader {
    int width = 0, height = 0, depth = 1;
    int channels = 0;
    int alpha_channel = -1;  ///< the alpha channel's index, -1 for none
    PixelType type = PixelType::other;  ///< the first channel's format
    std::string type_name;              ///< as OpenImageIO names it, for messages
};

class ImageCodec {
  public:
    virtual ~ImageCodec() = default;
    /// Writes width × height pixels of `channels` interleaved samples of `type` (u8 or f32),
    /// in the format the file's extension names.
    virtual std::string write(const std::string& path, int width, int height, int channels,
                              PixelType type, const void* pixels) const = 0;
    /// The headers of the file's pages (at most `max_pages`); alpha is kept as stored.
    virtual std::string read_headers(const std::string& path, std::size_t max_pages,
                                     std::vector<ImageHeader>& out) const = 0;
    /// The first `channels` channels of pages [first, first + count), converted to `type`,
    /// one after the other into `out` (room for count × width × height × channels samples).
    virtual std::string read_pixels(const std::string& path, int first, int count, int channels,
                                    PixelType type, void* out) const = 0;
};

/// The module's codec, loaded on the first call (thread-safe). Throws common::FormatError
/// naming the module and the loader's reason when it cannot be loaded. The module is looked
/// for at $FOVEA_IMAGE_MODULE when that is set (and only there), else beside the program's
/// binary, then where the build put it.
const ImageCodec& image_codec();

}  // namespace fovea::common

/// The module's one entry point (C linkage, so dlsym finds it by this name).
extern "C" const fovea::common::ImageCodec* fovea_image_codec_v1();
