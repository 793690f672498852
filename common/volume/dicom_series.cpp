// A folder holding one DICOM series, read through GDCM (the only GDCM user).
//
// Three steps, so that nothing is allocated from a number no one checked:
//  1. every file's header (GDCM reads up to the pixel data and stops): series, geometry and
//     pixel format, each checked against the first slice;
//  2. the slices ordered by their position along the slice normal, ImagePositionPatient ·
//     (row direction × column direction) — never by file name or InstanceNumber, which
//     writers fill as they like — and the gaps checked for uniformity;
//  3. the pixels, decoded by gdcm::ImageReader (any transfer syntax GDCM has a codec for),
//     rescaled with each slice's own slope and intercept.
//
// World frame: DICOM's patient coordinates are LPS (+x to the patient's left, +y posterior);
// fovea's world is NIfTI's RAS, so the affine's x and y rows are negated.
#include <gdcmDataSet.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmReader.h>
#include <gdcmStringFilter.h>
#include <gdcmTag.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <vector>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::common {
namespace {

namespace fs = std::filesystem;

// Slice gaps may differ from the median gap by this fraction of it (writers print positions
// with a few decimals, so exact equality is too strict; a missing slice doubles a gap).
constexpr double gap_tolerance = 0.01;
// Two slices closer than this along the normal (mm) are the same position.
constexpr double duplicate_mm = 1e-3;
// Direction cosines of two slices agree to this much.
constexpr double orientation_tolerance = 1e-4;

const gdcm::Tag tag_series_uid(0x0020, 0x000e), tag_series_description(0x0008, 0x103e),
    tag_rows(0x0028, 0x0010), tag_columns(0x0028, 0x0011), tag_orientation(0x0020, 0x0037),
    tag_position(0x0020, 0x0032), tag_pixel_spacing(0x0028, 0x0030), tag_slope(0x0028, 0x1053),
    tag_intercept(0x0028, 0x1052), tag_samples_per_pixel(0x0028, 0x0002),
    tag_frames(0x0028, 0x0008), tag_bits_allocated(0x0028, 0x0100), tag_bits_stored(0x0028, 0x0101),
    tag_high_bit(0x0028, 0x0102), tag_pixel_representation(0x0028, 0x0103),
    tag_slice_thickness(0x0018, 0x0050), tag_photometric(0x0028, 0x0004),
    tag_pixel_data(0x7fe0, 0x0010), tag_media_sop_class(0x0002, 0x0002);

// The Media Storage Directory (DICOMDIR) lists files; it holds no image.
constexpr std::string_view dicomdir_sop_class = "1.2.840.10008.1.3.10";

/// What one file's header says, as far as the volume needs it.
struct SliceHeader {
    std::string file;
    std::string series_uid, series_description;
    std::int64_t rows = 0, columns = 0;
    std::array<double, 6> orientation{};
    Vec3 position{};
    std::array<double, 2> pixel_spacing{};  // between rows, between columns (mm)
    double slope = 1, intercept = 0;
    int bits_allocated = 0, bits_stored = 0, pixel_representation = 0;
    double slice_thickness = 0;
    double along_normal = 0;  // position · normal, step 2
};

std::string trim(std::string s) {
    const auto not_space = [](unsigned char c) { return c != ' ' && c != '\0' && c != '\t'; };
    s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
    s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
    return s;
}

std::string tag_name(const gdcm::Tag& tag) {
    std::ostringstream out;
    out << tag;  // "(0020,0032)"
    return out.str();
}

class HeaderFields {
  public:
    HeaderFields(const gdcm::File& file, std::string where) : m_where(std::move(where)) {
        m_filter.SetFile(file);
        m_data_set = &file.GetDataSet();
    }
    bool has(const gdcm::Tag& tag) const {
        return m_data_set->FindDataElement(tag) && !m_data_set->GetDataElement(tag).IsEmpty();
    }
    std::string text(const gdcm::Tag& tag) const {
        return has(tag) ? trim(m_filter.ToString(tag)) : std::string();
    }
    /// The numbers of a DS/IS/US value ("a\b\c"); exactly `count` of them, else FormatError.
    std::vector<double> numbers(const gdcm::Tag& tag, const char* name, std::size_t count) const {
        if (!has(tag)) fail(tag, name, "missing");
        const std::string value = text(tag);
        std::vector<double> out;
        std::stringstream in(value);
        std::string item;
        while (std::getline(in, item, '\\')) {
            item = trim(item);
            char* end = nullptr;
            const double v = std::strtod(item.c_str(), &end);
            if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v)) {
                fail(tag, name, "'" + value + "' is not a list of numbers");
            }
            out.push_back(v);
        }
        if (out.size() != count) {
            fail(tag, name,
                 "'" + value + "' has " + std::to_string(out.size()) + " values, expected " +
                     std::to_string(count));
        }
        return out;
    }
    double number(const gdcm::Tag& tag, const char* name) const { return numbers(tag, name, 1)[0]; }
    double number_or(const gdcm::Tag& tag, const char* name, double fallback) const {
        return has(tag) ? number(tag, name) : fallback;
    }
    [[noreturn]] void fail(const gdcm::Tag& tag, const char* name, const std::string& what) const {
        throw FormatError(m_where + ": " + name + " " + tag_name(tag) + " " + what);
    }

  private:
    std::string m_where;
    gdcm::StringFilter m_filter;
    const gdcm::DataSet* m_data_set = nullptr;
};

Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

SliceHeader read_slice_header(const std::string& file) {
    gdcm::Reader reader;
    reader.SetFileName(file.c_str());
    if (!reader.ReadUpToTag(tag_pixel_data)) {
        throw FormatError(file + ": GDCM cannot read the DICOM header");
    }
    const HeaderFields f(reader.GetFile(), file);
    SliceHeader h;
    h.file = file;
    if (reader.GetFile().GetHeader().FindDataElement(tag_media_sop_class)) {
        gdcm::StringFilter meta;
        meta.SetFile(reader.GetFile());
        if (trim(meta.ToString(tag_media_sop_class)) == dicomdir_sop_class) return {};
    }

    h.series_uid = f.text(tag_series_uid);
    h.series_description = f.text(tag_series_description);
    const double samples = f.number_or(tag_samples_per_pixel, "SamplesPerPixel", 1);
    if (samples != 1) {
        f.fail(tag_samples_per_pixel, "SamplesPerPixel",
               "is " + f.text(tag_samples_per_pixel) + " (" + f.text(tag_photometric) +
                   "): colour images are not read, only one gray sample per pixel");
    }
    const double frames = f.number_or(tag_frames, "NumberOfFrames", 1);
    if (frames != 1) {
        f.fail(tag_frames, "NumberOfFrames",
               "is " + f.text(tag_frames) +
                   ": multi-frame images are not read, only one slice per file");
    }
    h.rows = static_cast<std::int64_t>(f.number(tag_rows, "Rows"));
    h.columns = static_cast<std::int64_t>(f.number(tag_columns, "Columns"));
    const auto o = f.numbers(tag_orientation, "ImageOrientationPatient", 6);
    std::copy(o.begin(), o.end(), h.orientation.begin());
    const auto p = f.numbers(tag_position, "ImagePositionPatient", 3);
    h.position = {p[0], p[1], p[2]};
    const auto s = f.numbers(tag_pixel_spacing, "PixelSpacing", 2);
    h.pixel_spacing = {s[0], s[1]};
    if (!(s[0] > 0) || !(s[1] > 0)) {
        f.fail(tag_pixel_spacing, "PixelSpacing", "must be two numbers > 0");
    }
    h.slope = f.number_or(tag_slope, "RescaleSlope", 1);
    h.intercept = f.number_or(tag_intercept, "RescaleIntercept", 0);
    if (h.slope == 0) f.fail(tag_slope, "RescaleSlope", "is 0");
    h.bits_allocated = static_cast<int>(f.number(tag_bits_allocated, "BitsAllocated"));
    h.bits_stored = static_cast<int>(f.number_or(tag_bits_stored, "BitsStored", h.bits_allocated));
    const int high_bit = static_cast<int>(f.number_or(tag_high_bit, "HighBit", h.bits_stored - 1));
    h.pixel_representation =
        static_cast<int>(f.number_or(tag_pixel_representation, "PixelRepresentation", 0));
    if (h.bits_allocated != 8 && h.bits_allocated != 16 && h.bits_allocated != 32) {
        f.fail(tag_bits_allocated, "BitsAllocated",
               "is " + std::to_string(h.bits_allocated) + ", expected 8, 16 or 32");
    }
    if (h.bits_stored == 32 && h.pixel_representation == 0) {
        f.fail(tag_bits_stored, "BitsStored",
               "is 32 with unsigned samples, which fovea does not read (at most 31 bits "
               "unsigned, or 32 signed)");
    }
    if (h.bits_stored < 1 || h.bits_stored > h.bits_allocated || high_bit != h.bits_stored - 1) {
        f.fail(tag_bits_stored, "BitsStored",
               "is " + std::to_string(h.bits_stored) + " with HighBit " + std::to_string(high_bit) +
                   ", expected 1..BitsAllocated and HighBit one less");
    }
    h.slice_thickness = f.number_or(tag_slice_thickness, "SliceThickness", 0);
    return h;
}

/// True when the file carries the DICOM Part 10 preamble: "DICM" at byte 128.
bool has_dicom_magic(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    char bytes[132];
    if (!in.read(bytes, sizeof bytes)) return false;
    return std::memcmp(bytes + 128, "DICM", 4) == 0;
}

std::vector<std::string> dicom_files_in(const fs::path& folder) {
    std::vector<std::string> files;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
        if (!entry.is_regular_file(ec)) continue;
        if (has_dicom_magic(entry.path())) files.push_back(entry.path().string());
        // More files than a volume may have slices: refuse before reading any header.
        if (files.size() > static_cast<std::size_t>(volume_limits::max_side)) {
            throw FormatError(folder.string() + ": more than " +
                              std::to_string(volume_limits::max_side) +
                              " DICOM files, more slices than a volume may have");
        }
    }
    if (ec) throw FormatError(folder.string() + ": cannot list the folder (" + ec.message() + ")");
    std::sort(files.begin(), files.end());
    return files;
}

/// Every file must belong to one series; several are named with their file counts.
void check_one_series(const std::string& folder, const std::vector<SliceHeader>& slices) {
    std::map<std::string, std::pair<std::string, std::size_t>> series;
    for (const auto& s : slices) {
        auto& entry = series[s.series_uid];
        entry.first = s.series_description;
        ++entry.second;
    }
    if (series.size() == 1) return;
    std::string list;
    for (const auto& [uid, what] : series) {
        if (!list.empty()) list += "; ";
        list += (uid.empty() ? std::string("(no SeriesInstanceUID)") : uid) +
                (what.first.empty() ? std::string() : " '" + what.first + "'") + ": " +
                std::to_string(what.second) + " files";
    }
    throw FormatError(folder + ": " + std::to_string(series.size()) +
                      " DICOM series in one folder, expected one (SeriesInstanceUID " +
                      tag_name(tag_series_uid) + "): " + list +
                      "; put each series in its own folder");
}

/// Geometry and pixel format must match the first slice.
void check_same_grid(const SliceHeader& first, const SliceHeader& s) {
    const auto mismatch = [&](const char* what, const std::string& a, const std::string& b) {
        throw FormatError(s.file + ": " + what + " is " + b + " but " + first.file + " has " + a +
                          "; every slice of a series must match");
    };
    if (s.rows != first.rows || s.columns != first.columns) {
        mismatch("Rows x Columns",
                 std::to_string(first.rows) + " x " + std::to_string(first.columns),
                 std::to_string(s.rows) + " x " + std::to_string(s.columns));
    }
    for (int i = 0; i < 6; ++i) {
        if (std::abs(s.orientation[i] - first.orientation[i]) > orientation_tolerance) {
            const auto text = [](const std::array<double, 6>& o) {
                std::ostringstream out;
                for (int j = 0; j < 6; ++j) out << (j ? "\\" : "") << o[j];
                return out.str();
            };
            mismatch("ImageOrientationPatient", text(first.orientation), text(s.orientation));
        }
    }
    for (int i = 0; i < 2; ++i) {
        if (std::abs(s.pixel_spacing[i] - first.pixel_spacing[i]) > 1e-4 * first.pixel_spacing[i]) {
            mismatch(
                "PixelSpacing",
                std::to_string(first.pixel_spacing[0]) + "\\" +
                    std::to_string(first.pixel_spacing[1]),
                std::to_string(s.pixel_spacing[0]) + "\\" + std::to_string(s.pixel_spacing[1]));
        }
    }
    if (s.bits_allocated != first.bits_allocated || s.bits_stored != first.bits_stored ||
        s.pixel_representation != first.pixel_representation) {
        const auto text = [](const SliceHeader& h) {
            return std::to_string(h.bits_stored) + " of " + std::to_string(h.bits_allocated) +
                   (h.pixel_representation ? " bits signed" : " bits unsigned");
        };
        mismatch("the pixel format", text(first), text(s));
    }
}

/// Reads one stored sample, masked to BitsStored and sign-extended when signed.
template <class T>
std::int32_t stored_sample(const char* bytes, std::size_t i, int bits_stored, bool is_signed) {
    T raw;
    std::memcpy(&raw, bytes + i * sizeof(T), sizeof(T));
    auto value = static_cast<std::uint64_t>(static_cast<std::make_unsigned_t<T>>(raw));
    const std::uint64_t mask = bits_stored >= 64 ? ~0ull : (1ull << bits_stored) - 1;
    value &= mask;
    if (is_signed && (value >> (bits_stored - 1)) != 0) {
        return static_cast<std::int32_t>(static_cast<std::int64_t>(value) -
                                         (std::int64_t{1} << bits_stored));
    }
    return static_cast<std::int32_t>(value);
}

/// The samples of one decoded slice as stored integers.
void decode_slice(const SliceHeader& h, std::int64_t count, std::int32_t* out) {
    gdcm::ImageReader reader;
    reader.SetFileName(h.file.c_str());
    if (!reader.Read()) throw FormatError(h.file + ": GDCM cannot decode the image");
    const gdcm::Image& image = reader.GetImage();
    const gdcm::PixelFormat& format = image.GetPixelFormat();
    if (format.GetSamplesPerPixel() != 1) {
        throw FormatError(h.file + ": " + std::to_string(format.GetSamplesPerPixel()) +
                          " samples per pixel after decoding, expected one gray sample");
    }
    const std::size_t length = image.GetBufferLength();
    const std::size_t width = static_cast<std::size_t>(h.bits_allocated / 8);
    if (length != static_cast<std::size_t>(count) * width) {
        throw FormatError(h.file + ": the pixel data decodes to " + std::to_string(length) +
                          " bytes, Rows x Columns x BitsAllocated/8 is " +
                          std::to_string(static_cast<std::size_t>(count) * width) + " (PixelData " +
                          tag_name(tag_pixel_data) + ")");
    }
    std::vector<char> buffer(length);
    if (!image.GetBuffer(buffer.data())) {
        throw FormatError(h.file + ": GDCM cannot decode the pixel data (transfer syntax " +
                          std::string(image.GetTransferSyntax().GetString()) + ")");
    }
    const bool is_signed = h.pixel_representation == 1;
    for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) {
        switch (width) {
            case 1:
                out[i] = stored_sample<std::int8_t>(buffer.data(), i, h.bits_stored, is_signed);
                break;
            case 2:
                out[i] = stored_sample<std::int16_t>(buffer.data(), i, h.bits_stored, is_signed);
                break;
            default:
                out[i] = stored_sample<std::int32_t>(buffer.data(), i, h.bits_stored, is_signed);
        }
    }
}

/// The type that holds every rescaled value exactly: an integer type when slopes and
/// intercepts are integers and the range fits, else f32.
ScalarType choose_type(const std::vector<SliceHeader>& slices, double lo, double hi) {
    const bool integral = std::all_of(slices.begin(), slices.end(), [](const SliceHeader& s) {
        return s.slope == std::round(s.slope) && s.intercept == std::round(s.intercept);
    });
    if (!integral) return ScalarType::f32;
    if (slices.front().bits_allocated == 8 && lo >= 0 && hi <= 255) return ScalarType::u8;
    const bool fits_i16 = lo >= -32768 && hi <= 32767;
    const bool fits_u16 = lo >= 0 && hi <= 65535;
    if (slices.front().pixel_representation == 0 && fits_u16) return ScalarType::u16;
    if (fits_i16) return ScalarType::i16;
    if (fits_u16) return ScalarType::u16;
    return ScalarType::f32;
}

}  // namespace

bool is_dicom_file(const std::filesystem::path& path) { return has_dicom_magic(path); }

bool holds_dicom_files(const std::filesystem::path& folder) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
        if (entry.is_regular_file(ec) && has_dicom_magic(entry.path())) return true;
    }
    return false;
}

Volume read_dicom_series(const std::filesystem::path& path) {
    const std::string folder = path.string();
    if (!fs::is_directory(path)) throw FormatError(folder + ": not a folder");

    // Step 1: the headers.
    std::vector<SliceHeader> slices;
    for (const auto& file : dicom_files_in(path)) {
        SliceHeader h = read_slice_header(file);
        if (!h.file.empty()) slices.push_back(std::move(h));
    }
    if (slices.empty()) {
        throw FormatError(folder + ": no DICOM image files (none has \"DICM\" at byte 128)");
    }
    check_one_series(folder, slices);
    const SliceHeader& first = slices.front();
    for (const auto& s : slices) check_same_grid(first, s);
    const Dims3 dims{first.columns, first.rows, static_cast<std::int64_t>(slices.size())};
    check_dims(dims, folder + " (Columns, Rows, number of slices)");

    // Step 2: order along the normal and check the gaps.
    const Vec3 row_dir{first.orientation[0], first.orientation[1], first.orientation[2]};
    const Vec3 col_dir{first.orientation[3], first.orientation[4], first.orientation[5]};
    const Vec3 normal = cross(row_dir, col_dir);
    if (std::abs(dot(normal, normal) - 1) > 1e-3 || std::abs(dot(row_dir, col_dir)) > 1e-3) {
        throw FormatError(first.file + ": ImageOrientationPatient " + tag_name(tag_orientation) +
                          " is not two orthogonal unit vectors");
    }
    for (auto& s : slices) s.along_normal = dot(s.position, normal);
    std::sort(slices.begin(), slices.end(), [](const SliceHeader& a, const SliceHeader& b) {
        return a.along_normal < b.along_normal;
    });
    // One slice: its thickness (else 1 mm) along the normal.
    double gap = slices.front().slice_thickness > 0 ? slices.front().slice_thickness : 1.0;
    Vec3 step{normal[0] * gap, normal[1] * gap, normal[2] * gap};
    if (slices.size() > 1) {
        std::vector<double> gaps;
        for (std::size_t k = 1; k < slices.size(); ++k) {
            const double g = slices[k].along_normal - slices[k - 1].along_normal;
            if (g < duplicate_mm) {
                throw FormatError(folder + ": " + slices[k - 1].file + " and " + slices[k].file +
                                  " lie at the same position along the slice normal "
                                  "(ImagePositionPatient " +
                                  tag_name(tag_position) + "): a duplicated slice");
            }
            gaps.push_back(g);
        }
        std::vector<double> sorted = gaps;
        std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
        const double median = sorted[sorted.size() / 2];
        for (std::size_t k = 0; k < gaps.size(); ++k) {
            if (std::abs(gaps[k] - median) > gap_tolerance * median) {
                std::ostringstream out;
                out << folder << ": the gap between " << slices[k].file << " and "
                    << slices[k + 1].file << " is " << gaps[k]
                    << " mm but the series' median gap is " << median << " mm (more than "
                    << gap_tolerance * 100
                    << " % apart): a missing slice or a non-uniform series (ImagePositionPatient "
                    << tag_name(tag_position) << ")";
                throw FormatError(out.str());
            }
        }
        // The third axis runs from the first slice to the last, so a tilted stack (a gantry
        // tilt: positions not along the normal) keeps its true positions as a shear.
        const auto& p0 = slices.front().position;
        const auto& pn = slices.back().position;
        const double n = static_cast<double>(slices.size() - 1);
        step = {(pn[0] - p0[0]) / n, (pn[1] - p0[1]) / n, (pn[2] - p0[2]) / n};
        gap = std::sqrt(dot(step, step));
        // Every slice on that line, also across the plane (the gaps above are along the normal).
        for (std::size_t k = 1; k + 1 < slices.size(); ++k) {
            const auto& p = slices[k].position;
            const double kd = static_cast<double>(k);
            const Vec3 off{p[0] - p0[0] - kd * step[0], p[1] - p0[1] - kd * step[1],
                           p[2] - p0[2] - kd * step[2]};
            if (std::sqrt(dot(off, off)) > gap_tolerance * gap) {
                std::ostringstream out;
                out << folder << ": " << slices[k].file << " lies " << std::sqrt(dot(off, off))
                    << " mm off the line from the first slice to the last "
                       "(ImagePositionPatient "
                    << tag_name(tag_position) << "): the slices are not one straight stack";
                throw FormatError(out.str());
            }
        }
    }

    // Step 3: the pixels, stored values first (the output type depends on their range).
    const std::int64_t per_slice = dims[0] * dims[1];
    // One 4-byte copy of the stored values is held until the type is known.
    std::vector<std::int32_t> stored(static_cast<std::size_t>(voxel_count(dims)));
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (std::size_t k = 0; k < slices.size(); ++k) {
        std::int32_t* one = stored.data() + k * static_cast<std::size_t>(per_slice);
        decode_slice(slices[k], per_slice, one);
        const auto [mn, mx] = std::minmax_element(one, one + per_slice);
        for (const double v : {static_cast<double>(*mn), static_cast<double>(*mx)}) {
            const double r = slices[k].slope * v + slices[k].intercept;
            lo = std::min(lo, r);
            hi = std::max(hi, r);
        }
    }
    const ScalarType type = choose_type(slices, lo, hi);

    const Vec3 spacing{first.pixel_spacing[1], first.pixel_spacing[0], gap};
    Volume volume(dims, type, spacing);
    visit_samples(volume, [&](auto& out) {
        using T = typename std::decay_t<decltype(out)>::value_type;
        for (std::size_t k = 0; k < slices.size(); ++k) {
            const double slope = slices[k].slope, intercept = slices[k].intercept;
            const std::size_t base = k * static_cast<std::size_t>(per_slice);
            for (std::size_t i = 0; i < static_cast<std::size_t>(per_slice); ++i) {
                const double r = slope * static_cast<double>(stored[base + i]) + intercept;
                out[base + i] = static_cast<T>(r);
            }
        }
    });

    // The affine: column spacing along the row direction (x = column index), row spacing along
    // the column direction (y = row index), the slice step; then LPS to RAS.
    Affine lps;
    const auto& origin = slices.front().position;
    for (int r = 0; r < 3; ++r) {
        lps.m[r * 4 + 0] = row_dir[r] * spacing[0];
        lps.m[r * 4 + 1] = col_dir[r] * spacing[1];
        lps.m[r * 4 + 2] = step[r];
        lps.m[r * 4 + 3] = origin[r];
    }
    Affine ras = lps;
    for (int c = 0; c < 4; ++c) {
        ras.m[0 * 4 + c] = -lps.m[0 * 4 + c];
        ras.m[1 * 4 + c] = -lps.m[1 * 4 + c];
    }
    for (double& v : ras.m) v = v == 0 ? 0.0 : v;  // no -0 from the negation in printouts
    volume.set_affine(ras);
    volume.set_source(folder);
    return volume;
}

}  // namespace fovea::common
