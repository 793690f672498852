// Dispatch from a spec or path to the reader for its format, and slice images for viewing.
#include "common/volume/volume_io.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <tuple>
#include <vector>

#include "common/image/image_codec.hpp"
#include "common/util/errors.hpp"
#include "common/volume/phantom.hpp"

namespace fovea::common {
namespace {

enum class Format { nifti, nrrd, metaimage, den, raw, image_stack };

struct Suffix {
    std::string_view text;
    Format format;
};

// Longest first, so ".nii.gz" wins over a bare ".gz".
constexpr std::array<Suffix, 14> suffixes{{
    {".nii.gz", Format::nifti},
    {".hdr.gz", Format::nifti},
    {".img.gz", Format::nifti},
    {".nrrd", Format::nrrd},
    {".nhdr", Format::nrrd},
    {".tiff", Format::image_stack},
    {".nii", Format::nifti},
    {".hdr", Format::nifti},
    {".img", Format::nifti},
    {".den", Format::den},
    {".mha", Format::metaimage},
    {".mhd", Format::metaimage},
    {".raw", Format::raw},
    {".tif", Format::image_stack},
}};

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

/// The known suffix `file_name` ends with (case-insensitive), if any.
const Suffix* find_suffix(const std::string& file_name) {
    const std::string name = lower(file_name);
    for (const auto& s : suffixes) {
        if (name.size() > s.text.size() && name.ends_with(s.text)) return &s;
    }
    return nullptr;
}

/// The file-name part of a path, also for a folder given with a trailing slash.
std::filesystem::path last_component(const std::filesystem::path& path) {
    auto p = path;
    if (!p.has_filename() && p.has_parent_path()) p = p.parent_path();
    return p.filename();
}

}  // namespace

Volume load_volume(const std::string& spec) {
    if (is_phantom_spec(spec)) return make_phantom(parse_phantom_spec(spec));

    const std::filesystem::path path(spec);
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(status)) throw FormatError(spec + ": no such file or folder");
    if (std::filesystem::is_directory(status)) {
        return holds_dicom_files(path) ? read_dicom_series(path) : read_image_stack(path);
    }

    const Suffix* suffix = find_suffix(path.filename().string());
    if (suffix == nullptr) {
        throw FormatError(spec +
                          ": unknown volume format (expected .nii, .nii.gz, .nrrd, .nhdr, .mha, "
                          ".mhd, .den, .raw, .tif, .tiff, a folder of slices or of one DICOM "
                          "series, or phantom:NAME:SIZE)");
    }
    switch (suffix->format) {
        case Format::nifti:
            return read_nifti(path);
        case Format::nrrd:
            return read_nrrd(path);
        case Format::metaimage:
            return read_metaimage(path);
        case Format::den:
            return read_den(path);
        case Format::raw:
            return read_raw(path);
        case Format::image_stack:
            return read_image_stack(path);
    }
    throw FormatError(spec + ": unknown volume format");
}

std::string dataset_name(const std::filesystem::path& path) {
    const std::string file = last_component(path).string();
    if (const Suffix* suffix = find_suffix(file)) {
        return file.substr(0, file.size() - suffix->text.size());
    }
    // A folder of slices, or an unknown extension: the name less its last extension, if any.
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return file;
    const auto stem = last_component(path).stem().string();
    return stem.empty() ? file : stem;
}

bool looks_like_volume(const std::filesystem::path& path) {
    const Suffix* suffix = find_suffix(path.filename().string());
    // The .img of an Analyze/NIfTI pair is read through its .hdr, and NAME.raw beside
    // NAME.mhd is that MetaImage's data (ITK's default pair); listing both would show the
    // data set twice.
    if (suffix == nullptr || suffix->text == ".img" || suffix->text == ".img.gz") return false;
    if (suffix->text == ".raw") {
        auto header = path;
        header.replace_extension(".mhd");
        std::error_code ec;
        if (std::filesystem::exists(header, ec)) return false;
    }
    return true;
}

bool looks_like_volume_folder(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::is_directory(path, ec)) return false;
    for (const auto& entry : std::filesystem::directory_iterator(path, ec)) {
        if (!entry.is_regular_file(ec)) continue;
        if (is_slice_image_name(entry.path()) || is_dicom_file(entry.path())) return true;
    }
    return false;
}

void write_volume(const Volume& volume, const std::filesystem::path& path) {
    const std::string name = lower(path.filename().string());
    if (name.ends_with(".nrrd") || name.ends_with(".nhdr")) {
        write_nrrd(volume, path);
    } else if (name.ends_with(".nii") || name.ends_with(".nii.gz")) {
        write_nifti(volume, path);
    } else {
        throw FormatError(path.string() +
                          ": cannot write this format (expected .nrrd, .nhdr, .nii or .nii.gz)");
    }
}

void write_slice_image(const Volume& volume, int axis, std::int64_t index,
                       const std::filesystem::path& path, double lo, double hi) {
    const std::string name = path.string();
    if (axis < 0 || axis > 2) {
        throw UsageError(name + ": slice axis " + std::to_string(axis) + " is not 0, 1 or 2");
    }
    const auto& d = volume.dims();
    if (index < 0 || index >= d[axis]) {
        throw UsageError(name + ": slice " + std::to_string(index) + " is outside [0, " +
                         std::to_string(d[axis]) + ") along axis " + std::to_string(axis));
    }
    // In-plane axes: u runs along image columns, v upward along image rows.
    const int u_axis = axis == 0 ? 1 : 0;
    const int v_axis = axis == 2 ? 1 : 2;
    const std::int64_t width = d[u_axis], height = d[v_axis];

    if (lo == 0 && hi == 0) std::tie(lo, hi) = volume.value_range();
    const bool as_is = volume.type() == ScalarType::u8;
    const double range = hi > lo ? hi - lo : 0.0;

    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(width * height));
    std::array<std::int64_t, 3> p{};
    p[axis] = index;
    for (std::int64_t r = 0; r < height; ++r) {
        p[v_axis] = height - 1 - r;  // row 0 is the top, the largest v
        for (std::int64_t c = 0; c < width; ++c) {
            p[u_axis] = c;
            const double v = volume.value_at(p[0], p[1], p[2]);
            // Divide last, so that the window's midpoint lands on 127.5 exactly.
            const double q = as_is ? v
                             : range > 0
                                 ? std::clamp(std::round((v - lo) * 255.0 / range), 0.0, 255.0)
                                 : 0.0;
            pixels[static_cast<std::size_t>(r * width + c)] = static_cast<std::uint8_t>(q);
        }
    }

    const std::string error = image_codec().write(
        name, static_cast<int>(width), static_cast<int>(height), 1, PixelType::u8, pixels.data());
    if (!error.empty()) throw FormatError(name + ": " + error);
}

}  // namespace fovea::common
