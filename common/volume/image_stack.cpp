// Image stacks through the image module (OpenImageIO): a folder of 2-D slices, or a multi-page
// TIFF. A folder's spacing and placement come from its `volume.json` (keys in volume_io.hpp).
//
// Orientation: image row r, column c of slice k is voxel (x = c, y = r, z = k), a straight
// copy with no flip, so a stack's first row is y = 0. (write_slice_image draws +y upward for
// viewing; the two are not meant to round-trip.)
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/image/image_codec.hpp"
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
    return entry.is_regular_file() && is_slice_image_name(entry.path());
}

using nlohmann::json;

[[noreturn]] void bad_key(const std::string& sidecar, const std::string& key,
                          const std::string& what) {
    throw FormatError(sidecar + ": " + what + " (" + key + ")");
}

Vec3 read_vec3(const json& v, const std::string& sidecar, const char* key) {
    if (!v.is_array() || v.size() != 3 || !std::all_of(v.begin(), v.end(), [](const json& e) {
            return e.is_number() && std::isfinite(e.get<double>());
        })) {
        bad_key(sidecar, key, "expected an array of 3 finite numbers, got " + v.dump());
    }
    return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

/// Applies the folder's `volume.json` (keys in volume_io.hpp), when there is one.
void apply_sidecar(const std::filesystem::path& folder, Volume& volume) {
    const auto path = folder / "volume.json";
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return;
    const std::string sidecar = path.string();
    json meta;
    {
        std::ifstream in(path);
        if (!in) throw FormatError(sidecar + ": cannot open the sidecar");
        try {
            meta = json::parse(in);
        } catch (const json::exception& e) {
            throw FormatError(sidecar + ": not valid JSON: " + e.what());
        }
    }
    if (!meta.is_object()) throw FormatError(sidecar + ": expected a JSON object at the top");
    for (const auto& [key, value] : meta.items()) {
        if (key != "spacing" && key != "origin" && key != "affine") {
            bad_key(sidecar, key, "unknown key, expected \"spacing\", \"origin\" or \"affine\"");
        }
    }
    if (meta.contains("affine") && meta.contains("origin")) {
        bad_key(sidecar, "origin", "give either \"affine\" or \"origin\", not both");
    }

    std::optional<Vec3> spacing;
    if (meta.contains("spacing")) {
        spacing = read_vec3(meta["spacing"], sidecar, "spacing");
        for (double s : *spacing) {
            if (!(s > 0)) bad_key(sidecar, "spacing", "each spacing must be > 0");
        }
    }
    if (meta.contains("affine")) {
        const json& rows = meta["affine"];
        const bool shaped = rows.is_array() && rows.size() == 3 &&
                            std::all_of(rows.begin(), rows.end(), [](const json& r) {
                                return r.is_array() && r.size() == 4 &&
                                       std::all_of(r.begin(), r.end(), [](const json& e) {
                                           return e.is_number() && std::isfinite(e.get<double>());
                                       });
                            });
        if (!shaped) {
            bad_key(sidecar, "affine",
                    "expected 3 rows of 4 finite numbers (index to RAS mm), got " + rows.dump());
        }
        Affine affine;
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 4; ++c) affine.m[r * 4 + c] = rows[r][c].get<double>();
        }
        if (!affine.apply_inverse({0, 0, 0})) bad_key(sidecar, "affine", "the matrix is singular");
        Vec3 lengths{};
        for (int c = 0; c < 3; ++c) {
            lengths[c] = std::hypot(affine.m[c], affine.m[4 + c], affine.m[8 + c]);
        }
        if (spacing) {
            for (int c = 0; c < 3; ++c) {
                if (std::abs(lengths[c] - (*spacing)[c]) > 1e-6 * (*spacing)[c]) {
                    bad_key(sidecar, "spacing",
                            "spacing " + std::to_string((*spacing)[c]) + " on axis " +
                                std::to_string(c) + " disagrees with the affine's column " +
                                "length " + std::to_string(lengths[c]));
                }
            }
        }
        volume.set_spacing(lengths);
        volume.set_affine(affine);
        return;
    }
    const Vec3 s = spacing.value_or(Vec3{1, 1, 1});
    Affine affine = Affine::from_spacing(s);
    if (meta.contains("origin")) {
        const Vec3 origin = read_vec3(meta["origin"], sidecar, "origin");
        for (int r = 0; r < 3; ++r) affine.m[r * 4 + 3] = origin[r];
    }
    volume.set_spacing(s);
    volume.set_affine(affine);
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

std::optional<ScalarType> scalar_type_of(PixelType type) {
    switch (type) {
        case PixelType::u8:
            return ScalarType::u8;
        case PixelType::u16:
            return ScalarType::u16;
        case PixelType::i16:
            return ScalarType::i16;
        case PixelType::f32:
            return ScalarType::f32;
        case PixelType::other:
            break;
    }
    return std::nullopt;
}

PixelType pixel_type_of(ScalarType type) {
    switch (type) {
        case ScalarType::u8:
            return PixelType::u8;
        case ScalarType::u16:
            return PixelType::u16;
        case ScalarType::i16:
            return PixelType::i16;
        case ScalarType::f32:
            return PixelType::f32;
    }
    return PixelType::other;
}

/// One slice to read: a file and its subimage (page).
struct SliceRef {
    std::string file;
    int subimage = 0;
};

/// What every slice must share with the first.
struct SliceShape {
    int width = 0, height = 0, channels = 0;
    PixelType type = PixelType::other;
    std::string type_name;
};

std::vector<ImageHeader> read_headers(const std::string& file, std::size_t max_pages) {
    std::vector<ImageHeader> headers;
    const std::string error = image_codec().read_headers(file, max_pages, headers);
    if (!error.empty()) throw FormatError(file + ": " + error);
    return headers;
}

/// Checks one slice's spec against the shape (or sets the shape from the first slice).
void check_slice(const ImageHeader& spec, const std::string& where, SliceShape& shape, bool first,
                 const std::string& first_where) {
    if (spec.depth != 1) {
        throw FormatError(where + ": a 3-D image (depth " + std::to_string(spec.depth) +
                          ") cannot be a slice (depth)");
    }
    const bool gray = spec.channels == 1;
    const bool gray_alpha = spec.channels == 2 && spec.alpha_channel == 1;
    if (!gray && !gray_alpha) {
        throw FormatError(where + ": " + std::to_string(spec.channels) +
                          " channels, expected one gray channel (or gray + alpha) (channels)");
    }
    if (!scalar_type_of(spec.type)) {
        throw FormatError(where + ": unsupported pixel format " + spec.type_name +
                          ", expected uint8, uint16, int16 or float (format)");
    }
    if (first) {
        shape = {spec.width, spec.height, spec.channels, spec.type, spec.type_name};
        return;
    }
    if (spec.width != shape.width || spec.height != shape.height) {
        throw FormatError(where + ": slice is " + std::to_string(spec.width) + "x" +
                          std::to_string(spec.height) + " but " + first_where + " is " +
                          std::to_string(shape.width) + "x" + std::to_string(shape.height) +
                          " (size)");
    }
    if (spec.channels != shape.channels || spec.type_name != shape.type_name) {
        throw FormatError(where + ": slice has " + std::to_string(spec.channels) + " channels of " +
                          spec.type_name + " but " + first_where + " has " +
                          std::to_string(shape.channels) + " of " + shape.type_name + " (format)");
    }
}

std::string slice_name(const SliceRef& ref, bool multipage) {
    return multipage ? ref.file + " page " + std::to_string(ref.subimage) : ref.file;
}

}  // namespace

bool is_slice_image_name(const std::filesystem::path& path) {
    const std::string file = path.filename().string();
    if (file.empty() || file.front() == '.') return false;
    const std::string ext = lower(path.extension().string());
    return std::find(std::begin(slice_extensions), std::end(slice_extensions), ext) !=
           std::end(slice_extensions);
}

Volume read_image_stack(const std::filesystem::path& path) {
    const std::string name = path.string();
    std::vector<SliceRef> slices;
    const bool multipage = !std::filesystem::is_directory(path);
    SliceShape shape;

    // Step 1: list the slices and check that they agree, reading headers only.
    if (multipage) {
        if (!std::filesystem::exists(path)) throw FormatError(name + ": no such file");
        // One page past the side limit, so check_dims names a stack that is too deep.
        const auto pages =
            read_headers(name, static_cast<std::size_t>(volume_limits::max_side) + 1);
        for (std::size_t page = 0; page < pages.size(); ++page) {
            const SliceRef ref{name, static_cast<int>(page)};
            check_slice(pages[page], slice_name(ref, true), shape, page == 0, name + " page 0");
            slices.push_back(ref);
        }
    } else {
        std::vector<std::string> files;
        std::error_code ec;
        for (const auto& entry : std::filesystem::directory_iterator(path, ec)) {
            if (is_slice_file(entry)) files.push_back(entry.path().string());
        }
        if (ec) throw FormatError(name + ": cannot list the folder (" + ec.message() + ")");
        std::sort(files.begin(), files.end(), natural_less);
        for (std::size_t i = 0; i < files.size(); ++i) {
            const auto first_page = read_headers(files[i], 1);
            if (first_page.empty()) throw FormatError(files[i] + ": the image has no pages");
            check_slice(first_page[0], files[i], shape, i == 0, files[0]);
            slices.push_back({files[i], 0});
        }
    }
    if (slices.empty()) {
        throw FormatError(name + ": no image slices found (expected .png, .tif, .pgm, ... files)");
    }
    const Dims3 dims{shape.width, shape.height, static_cast<std::int64_t>(slices.size())};
    check_dims(dims, name + " (slices)");

    // Step 2: the pixels, channel 0 of each slice, in the slices' own type.
    const ScalarType type = *scalar_type_of(shape.type);
    Volume volume(dims, type);
    const std::size_t slice_bytes =
        static_cast<std::size_t>(dims[0] * dims[1]) * bytes_per_sample(type);
    auto out = volume.bytes();
    const ImageCodec& codec = image_codec();
    if (multipage) {
        const std::string error = codec.read_pixels(name, 0, static_cast<int>(slices.size()), 1,
                                                    pixel_type_of(type), out.data());
        if (!error.empty()) throw FormatError(name + ": " + error);
    } else {
        for (std::size_t k = 0; k < slices.size(); ++k) {
            const std::string error = codec.read_pixels(
                slices[k].file, 0, 1, 1, pixel_type_of(type), out.data() + k * slice_bytes);
            if (!error.empty()) throw FormatError(slices[k].file + ": " + error);
        }
    }
    if (!multipage) apply_sidecar(path, volume);
    volume.set_source(name);
    return volume;
}

}  // namespace fovea::common
