// Image stacks through OpenImageIO: a folder of 2-D slices, or a multi-page TIFF.
//
// Orientation: image row r, column c of slice k is voxel (x = c, y = r, z = k), a straight
// copy with no flip, so a stack's first row is y = 0. (write_slice_image draws +y upward for
// viewing; the two are not meant to round-trip.)
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::common {
namespace {

/// Extensions taken as slices when a folder is read (compared lower-case).
constexpr std::string_view slice_extensions[] = {".png", ".tif", ".tiff", ".pgm", ".pnm",
                                                 ".bmp", ".jpg", ".jpeg", ".exr"};

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

bool is_slice_file(const std::filesystem::directory_entry& entry) {
    if (!entry.is_regular_file()) return false;
    const std::string file = entry.path().filename().string();
    if (file.empty() || file.front() == '.') return false;
    const std::string ext = lower(entry.path().extension().string());
    return std::find(std::begin(slice_extensions), std::end(slice_extensions), ext) !=
           std::end(slice_extensions);
}

/// Natural order: runs of digits compare by value, so "slice2" < "slice10".
bool natural_less(const std::string& a, const std::string& b) {
    std::size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
        const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
        if (da && db) {
            std::size_t ie = i, je = j;
            while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
            while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
            // Compare the values without leading zeros: longer is larger, then digit by digit.
            std::size_t is = i, js = j;
            while (is + 1 < ie && a[is] == '0') ++is;
            while (js + 1 < je && b[js] == '0') ++js;
            const std::string_view na(a.data() + is, ie - is), nb(b.data() + js, je - js);
            if (na.size() != nb.size()) return na.size() < nb.size();
            if (na != nb) return na < nb;
            i = ie;
            j = je;
        } else {
            if (a[i] != b[j]) return a[i] < b[j];
            ++i;
            ++j;
        }
    }
    if (a.size() - i != b.size() - j) return a.size() - i < b.size() - j;
    return a < b;
}

std::optional<ScalarType> scalar_type_of(OIIO::TypeDesc format) {
    switch (format.basetype) {
        case OIIO::TypeDesc::UINT8:
            return ScalarType::u8;
        case OIIO::TypeDesc::UINT16:
            return ScalarType::u16;
        case OIIO::TypeDesc::INT16:
            return ScalarType::i16;
        case OIIO::TypeDesc::FLOAT:
            return ScalarType::f32;
        default:
            return std::nullopt;
    }
}

OIIO::TypeDesc oiio_type_of(ScalarType type) {
    switch (type) {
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

/// One slice to read: a file and its subimage (page).
struct SliceRef {
    std::string file;
    int subimage = 0;
};

/// What every slice must share with the first.
struct SliceShape {
    int width = 0, height = 0, channels = 0;
    OIIO::TypeDesc format;
};

std::unique_ptr<OIIO::ImageInput> open_image(const std::string& file) {
    // Keep the gray channel as stored: with alpha present, OIIO would otherwise premultiply.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(file, &config);
    if (!in) throw FormatError(file + ": cannot read the image: " + OIIO::geterror());
    return in;
}

/// Checks one slice's spec against the shape (or sets the shape from the first slice).
void check_slice(const OIIO::ImageSpec& spec, const std::string& where, SliceShape& shape,
                 bool first, const std::string& first_where) {
    if (spec.depth != 1) {
        throw FormatError(where + ": a 3-D image (depth " + std::to_string(spec.depth) +
                          ") cannot be a slice (depth)");
    }
    const bool gray = spec.nchannels == 1;
    const bool gray_alpha = spec.nchannels == 2 && spec.alpha_channel == 1;
    if (!gray && !gray_alpha) {
        throw FormatError(where + ": " + std::to_string(spec.nchannels) +
                          " channels, expected one gray channel (or gray + alpha) (channels)");
    }
    const OIIO::TypeDesc format = spec.channelformat(0);
    if (!scalar_type_of(format)) {
        throw FormatError(where + ": unsupported pixel format " + std::string(format.c_str()) +
                          ", expected uint8, uint16, int16 or float (format)");
    }
    if (first) {
        shape = {spec.width, spec.height, spec.nchannels, format};
        return;
    }
    if (spec.width != shape.width || spec.height != shape.height) {
        throw FormatError(where + ": slice is " + std::to_string(spec.width) + "x" +
                          std::to_string(spec.height) + " but " + first_where + " is " +
                          std::to_string(shape.width) + "x" + std::to_string(shape.height) +
                          " (size)");
    }
    if (spec.nchannels != shape.channels || format != shape.format) {
        throw FormatError(where + ": slice has " + std::to_string(spec.nchannels) +
                          " channels of " + std::string(format.c_str()) + " but " + first_where +
                          " has " + std::to_string(shape.channels) + " of " +
                          std::string(shape.format.c_str()) + " (format)");
    }
}

std::string slice_name(const SliceRef& ref, bool multipage) {
    return multipage ? ref.file + " page " + std::to_string(ref.subimage) : ref.file;
}

}  // namespace

Volume read_image_stack(const std::filesystem::path& path) {
    const std::string name = path.string();
    std::vector<SliceRef> slices;
    const bool multipage = !std::filesystem::is_directory(path);
    SliceShape shape;

    // Step 1: list the slices and check that they agree, reading headers only.
    if (multipage) {
        if (!std::filesystem::exists(path)) throw FormatError(name + ": no such file");
        auto in = open_image(name);
        OIIO::ImageSpec spec;
        for (int page = 0; in->seek_subimage(page, 0, spec); ++page) {
            const SliceRef ref{name, page};
            check_slice(spec, slice_name(ref, true), shape, page == 0, name + " page 0");
            slices.push_back(ref);
            if (static_cast<std::int64_t>(slices.size()) > volume_limits::max_side) break;
        }
        in->close();
    } else {
        std::vector<std::string> files;
        std::error_code ec;
        for (const auto& entry : std::filesystem::directory_iterator(path, ec)) {
            if (is_slice_file(entry)) files.push_back(entry.path().string());
        }
        if (ec) throw FormatError(name + ": cannot list the folder (" + ec.message() + ")");
        std::sort(files.begin(), files.end(), natural_less);
        for (std::size_t i = 0; i < files.size(); ++i) {
            auto in = open_image(files[i]);
            check_slice(in->spec(), files[i], shape, i == 0, files[0]);
            in->close();
            slices.push_back({files[i], 0});
        }
    }
    if (slices.empty()) {
        throw FormatError(name + ": no image slices found (expected .png, .tif, .pgm, ... files)");
    }
    const Dims3 dims{shape.width, shape.height, static_cast<std::int64_t>(slices.size())};
    check_dims(dims, name + " (slices)");

    // Step 2: the pixels, channel 0 of each slice, in the slices' own type.
    const ScalarType type = *scalar_type_of(shape.format);
    Volume volume(dims, type);
    const std::size_t slice_bytes =
        static_cast<std::size_t>(dims[0] * dims[1]) * bytes_per_sample(type);
    auto out = volume.bytes();
    std::unique_ptr<OIIO::ImageInput> in;
    for (std::size_t k = 0; k < slices.size(); ++k) {
        if (!in || !multipage) in = open_image(slices[k].file);
        if (!in->read_image(slices[k].subimage, 0, 0, 1, oiio_type_of(type),
                            out.data() + k * slice_bytes)) {
            throw FormatError(slice_name(slices[k], multipage) +
                              ": cannot read the pixels: " + in->geterror());
        }
    }
    volume.set_source(name);
    return volume;
}

}  // namespace fovea::common
