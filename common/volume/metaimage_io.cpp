// MetaImage (ITK's MetaIO): a "Key = Value" text header, then the samples, attached (.mha,
// ElementDataFile = LOCAL) or in a file beside the header (.mhd). The keys read are listed in
// volume_io.hpp; the others (ITK's notes, ElementMin, …) are skipped, as MetaIO does.
//
// MetaIO itself is not on Debian apart from ITK's copy, and the header is simple, so it is
// parsed here. ElementDataFile must be the last key: the data starts on the next line.
// World frame: ITK reads Offset and TransformMatrix as LPS, so x and y are negated into RAS.
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::common {
namespace {

namespace fs = std::filesystem;

// A header longer than this is not a MetaImage header (ITK's are under 4 KiB).
constexpr std::size_t max_header_bytes = 1 << 20;
// Deflate cannot shrink data by more than about 1032:1 (see nifti_io.cpp).
constexpr std::uintmax_t max_deflate_ratio = 1100;

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r");
    if (b == std::string::npos) return {};
    const auto e = s.find_last_not_of(" \t\r");
    return s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

struct Header {
    std::map<std::string, std::string> fields;    // lower-case key → value
    std::map<std::string, std::string> spelling;  // lower-case key → as written
    std::uintmax_t data_offset = 0;               // in the header file, after ElementDataFile
};

class Fields {
  public:
    Fields(const Header& h, std::string file) : m_h(h), m_file(std::move(file)) {}

    bool has(const std::string& key) const { return m_h.fields.count(lower(key)) != 0; }
    /// The first of `keys` present (aliases), or nullopt.
    std::optional<std::string> first_of(std::initializer_list<const char*> keys) const {
        for (const char* k : keys) {
            if (has(k)) return std::string(k);
        }
        return std::nullopt;
    }
    std::string text(const std::string& key) const { return m_h.fields.at(lower(key)); }
    std::vector<double> numbers(const std::string& key, std::size_t count) const {
        const std::string value = text(key);
        std::istringstream in(value);
        std::vector<double> out;
        std::string item;
        while (in >> item) {
            char* end = nullptr;
            const double v = std::strtod(item.c_str(), &end);
            if (end != item.c_str() + item.size() || !std::isfinite(v)) {
                fail(key, "'" + value + "' is not a list of numbers");
            }
            out.push_back(v);
        }
        if (out.size() != count) {
            fail(key, "'" + value + "' has " + std::to_string(out.size()) + " values, expected " +
                          std::to_string(count));
        }
        return out;
    }
    bool boolean(const std::string& key, bool fallback) const {
        if (!has(key)) return fallback;
        const std::string v = lower(text(key));
        if (v == "true" || v == "1") return true;
        if (v == "false" || v == "0") return false;
        fail(key, "'" + text(key) + "' is not True or False");
    }
    [[noreturn]] void fail(const std::string& key, const std::string& what) const {
        const auto it = m_h.spelling.find(lower(key));
        throw FormatError(m_file + ": " + what + " (" +
                          (it != m_h.spelling.end() ? it->second : key) + ")");
    }

  private:
    const Header& m_h;
    std::string m_file;
};

Header read_header(const fs::path& path) {
    const std::string name = path.string();
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(name + ": cannot open the file");
    // At most max_header_bytes are read, so a binary file with no line ends costs no more.
    std::string text(max_header_bytes, '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));

    Header h;
    std::size_t at = 0;
    while (at < text.size()) {
        const auto newline = text.find('\n', at);
        if (newline == std::string::npos && text.size() == max_header_bytes) break;
        const auto next = newline == std::string::npos ? text.size() : newline + 1;
        const std::string line = text.substr(at, next - at);
        at = next;
        const auto eq = line.find('=');
        const std::string key = trim(line.substr(0, eq));
        if (eq == std::string::npos) {
            if (key.empty()) continue;
            throw FormatError(name + ": header line '" + key.substr(0, 60) +
                              "' is not 'Key = Value': not a MetaImage header");
        }
        h.fields[lower(key)] = trim(line.substr(eq + 1, line.find('\n') - eq - 1));
        h.spelling[lower(key)] = key;
        if (lower(key) == "elementdatafile") {
            h.data_offset = at;
            return h;
        }
    }
    if (text.size() == max_header_bytes) {
        throw FormatError(name + ": no ElementDataFile within the first " +
                          std::to_string(max_header_bytes) +
                          " bytes: not a MetaImage header (ElementDataFile)");
    }
    throw FormatError(name +
                      ": the header ends without ElementDataFile, which must be its last key "
                      "(ElementDataFile)");
}

struct ElementType {
    std::string_view name;
    ScalarType type;
    std::size_t file_bytes;  // one sample in the file
};

constexpr ElementType element_types[] = {
    {"MET_UCHAR", ScalarType::u8, 1},
    {"MET_CHAR", ScalarType::i16, 1},  // widened: fovea has no i8
    {"MET_USHORT", ScalarType::u16, 2},
    {"MET_SHORT", ScalarType::i16, 2},
    {"MET_FLOAT", ScalarType::f32, 4},
};

/// Inflates zlib data into exactly `out.size()` bytes; FormatError when short, long or corrupt.
void inflate_exactly(const std::string& name, const std::vector<unsigned char>& in,
                     std::span<std::byte> out) {
    // uLong is 64 bits on the LP64 systems fovea builds for, so one call covers any volume.
    uLongf out_len = out.size();
    uLong in_len = in.size();
    const int code =
        uncompress2(reinterpret_cast<Bytef*>(out.data()), &out_len, in.data(), &in_len);
    if (code == Z_OK && out_len == out.size()) return;
    std::string what;
    if (code == Z_OK) {
        what = "holds " + std::to_string(out_len) + " bytes, DimSize and ElementType need " +
               std::to_string(out.size());
    } else if (code == Z_BUF_ERROR) {
        what = "holds more than the " + std::to_string(out.size()) +
               " bytes DimSize and ElementType need";
    } else {
        what = "is corrupt or cut short (zlib: " + std::string(zError(code)) + ")";
    }
    throw FormatError(name + ": the compressed data " + what + " (CompressedData)");
}

}  // namespace

std::optional<std::filesystem::path> metaimage_data_file(const std::filesystem::path& path) {
    const Header header = read_header(path);
    const std::string data_name = header.fields.at("elementdatafile");
    if (lower(data_name) == "local") return std::nullopt;
    return path.parent_path() / data_name;
}

Volume read_metaimage(const std::filesystem::path& path) {
    const std::string name = path.string();
    std::error_code ec;
    const auto header_file_size = fs::file_size(path, ec);
    if (ec) throw FormatError(name + ": cannot read the file (" + ec.message() + ")");

    // Step 1: the header, every key checked before anything is allocated.
    const Header header = read_header(path);
    const Fields f(header, name);
    if (!f.has("ObjectType") || lower(f.text("ObjectType")) != "image") {
        f.fail("ObjectType", f.has("ObjectType")
                                 ? "ObjectType " + f.text("ObjectType") + ", expected Image"
                                 : "missing ObjectType = Image");
    }
    if (!f.has("NDims")) f.fail("NDims", "missing required key");
    const auto ndims_value = f.numbers("NDims", 1)[0];
    if (ndims_value != 2 && ndims_value != 3) {
        f.fail("NDims", "NDims " + f.text("NDims") + ", expected 3 (or 2: one slice)");
    }
    const auto ndims = static_cast<std::size_t>(ndims_value);
    if (!f.has("DimSize")) f.fail("DimSize", "missing required key");
    Dims3 dims{1, 1, 1};
    const auto sizes = f.numbers("DimSize", ndims);
    for (std::size_t i = 0; i < ndims; ++i) {
        if (sizes[i] != std::floor(sizes[i]) || sizes[i] < 1 ||
            sizes[i] > static_cast<double>(volume_limits::max_side)) {
            f.fail("DimSize", "DimSize " + f.text("DimSize") + " is not " + std::to_string(ndims) +
                                  " sizes in [1, " + std::to_string(volume_limits::max_side) + "]");
        }
        dims[i] = static_cast<std::int64_t>(sizes[i]);
    }
    check_dims(dims, name + " (DimSize)");

    if (!f.has("ElementType")) f.fail("ElementType", "missing required key");
    const std::string type_name = f.text("ElementType");
    const ElementType* element = nullptr;
    for (const auto& e : element_types) {
        if (e.name == type_name) element = &e;
    }
    if (element == nullptr) {
        f.fail("ElementType", "unsupported ElementType " + type_name +
                                  ", expected MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT or "
                                  "MET_FLOAT");
    }
    if (f.has("ElementNumberOfChannels") && f.numbers("ElementNumberOfChannels", 1)[0] != 1) {
        f.fail("ElementNumberOfChannels", "ElementNumberOfChannels " +
                                              f.text("ElementNumberOfChannels") +
                                              ", only one channel is read");
    }
    if (!f.boolean("BinaryData", true)) {
        f.fail("BinaryData", "ASCII data (BinaryData = False) is not read");
    }
    bool msb = f.boolean("BinaryDataByteOrderMSB", false);
    msb = f.boolean("ElementByteOrderMSB", msb);
    const bool compressed = f.boolean("CompressedData", false);

    Vec3 spacing{1, 1, 1};
    if (f.has("ElementSpacing")) {
        const auto s = f.numbers("ElementSpacing", ndims);
        for (std::size_t i = 0; i < ndims; ++i) {
            if (!(s[i] > 0)) f.fail("ElementSpacing", "each ElementSpacing must be > 0");
            spacing[i] = s[i];
        }
    }
    Vec3 offset{0, 0, 0};
    if (const auto key = f.first_of({"Offset", "Position", "Origin"})) {
        const auto o = f.numbers(*key, ndims);
        std::copy(o.begin(), o.end(), offset.begin());
    }
    // direction[i] is index axis i's unit vector in LPS (ITK: row i of TransformMatrix).
    std::array<Vec3, 3> direction{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    if (const auto key = f.first_of({"TransformMatrix", "Rotation", "Orientation"})) {
        const auto m = f.numbers(*key, ndims * ndims);
        for (std::size_t i = 0; i < ndims; ++i) {
            for (std::size_t j = 0; j < ndims; ++j) direction[i][j] = m[i * ndims + j];
        }
    }

    // Step 2: where the samples are, and that the file holds them.
    if (!f.has("ElementDataFile")) f.fail("ElementDataFile", "missing required key");
    const std::string data_name = f.text("ElementDataFile");
    const std::string data_lower = lower(data_name);
    if (data_lower == "list" || data_lower.starts_with("list ") ||
        data_name.find('%') != std::string::npos) {
        f.fail("ElementDataFile", "ElementDataFile " + data_name +
                                      ": slice lists and file patterns are not read; give LOCAL "
                                      "or one data file");
    }
    if (data_name.empty()) f.fail("ElementDataFile", "ElementDataFile is empty");
    const bool local = data_lower == "local";
    const fs::path data_path = local ? path : path.parent_path() / data_name;
    const std::string data_file = data_path.string();
    const auto data_size = local ? header_file_size : fs::file_size(data_path, ec);
    if (ec) {
        f.fail("ElementDataFile",
               "cannot read the data file " + data_file + " (" + ec.message() + ")");
    }
    const std::uintmax_t sample_count = static_cast<std::uintmax_t>(voxel_count(dims));
    const std::uintmax_t raw_bytes = sample_count * element->file_bytes;

    std::uintmax_t start = local ? header.data_offset : 0;
    if (f.has("HeaderSize")) {
        const double hs = f.numbers("HeaderSize", 1)[0];
        if (hs == -1) {
            if (compressed) f.fail("HeaderSize", "HeaderSize -1 with compressed data");
            if (data_size < raw_bytes) {
                f.fail("HeaderSize", data_file + " is " + std::to_string(data_size) +
                                         " bytes, shorter than the " + std::to_string(raw_bytes) +
                                         " bytes of samples");
            }
            start = data_size - raw_bytes;
        } else if (hs >= 0 && hs == std::floor(hs) && hs <= static_cast<double>(data_size)) {
            start += static_cast<std::uintmax_t>(hs);
        } else {
            f.fail("HeaderSize", "HeaderSize " + f.text("HeaderSize") +
                                     " is not -1 or a byte "
                                     "count within " +
                                     data_file);
        }
    }
    if (start > data_size) f.fail("ElementDataFile", data_file + " ends before its samples");
    std::uintmax_t stored_bytes = data_size - start;
    if (compressed && f.has("CompressedDataSize")) {
        const double cs = f.numbers("CompressedDataSize", 1)[0];
        if (cs < 0 || cs != std::floor(cs) || cs > static_cast<double>(stored_bytes)) {
            f.fail("CompressedDataSize", "CompressedDataSize " + f.text("CompressedDataSize") +
                                             " is more than the " + std::to_string(stored_bytes) +
                                             " bytes " + data_file + " holds after the header");
        }
        stored_bytes = static_cast<std::uintmax_t>(cs);
    }
    if (!compressed && stored_bytes < raw_bytes) {
        throw FormatError(data_file + ": truncated: " + std::to_string(stored_bytes) +
                          " bytes of samples, DimSize and ElementType need " +
                          std::to_string(raw_bytes) + " (DimSize)");
    }
    if (compressed && raw_bytes > stored_bytes * max_deflate_ratio + (1u << 20)) {
        throw FormatError(data_file + ": truncated: " + std::to_string(stored_bytes) +
                          " compressed bytes cannot hold the " + std::to_string(raw_bytes) +
                          " bytes DimSize and ElementType need (CompressedData)");
    }

    // Step 3: the samples, in the file's type, then widened or swapped in place.
    std::vector<unsigned char> packed;
    std::ifstream in(data_path, std::ios::binary);
    if (!in) throw FormatError(data_file + ": cannot open the data file");
    in.seekg(static_cast<std::streamoff>(start));
    Volume volume(dims, element->type, spacing);
    auto out = volume.bytes();
    const bool widen = element->file_bytes != bytes_per_sample(element->type);
    std::span<std::byte> target = out;
    if (widen || compressed) {
        // The file's bytes go to a staging buffer first: compressed input, or MET_CHAR.
        packed.resize(static_cast<std::size_t>(compressed ? stored_bytes : raw_bytes));
        if (!in.read(reinterpret_cast<char*>(packed.data()),
                     static_cast<std::streamsize>(packed.size()))) {
            throw FormatError(data_file + ": truncated while reading the samples");
        }
    } else if (!in.read(reinterpret_cast<char*>(out.data()),
                        static_cast<std::streamsize>(out.size()))) {
        throw FormatError(data_file + ": truncated while reading the samples");
    }
    if (compressed) {
        std::vector<unsigned char> raw(static_cast<std::size_t>(widen ? raw_bytes : 0));
        inflate_exactly(data_file, packed, widen ? std::as_writable_bytes(std::span(raw)) : target);
        packed = std::move(raw);
    }
    if (widen) {
        auto samples = volume.samples<std::int16_t>();
        for (std::size_t i = 0; i < samples.size(); ++i) {
            samples[i] = static_cast<std::int8_t>(packed[i]);
        }
    } else {
        const std::size_t width = element->file_bytes;
        if (width > 1 && msb != (std::endian::native == std::endian::big)) {
            for (std::size_t i = 0; i < out.size(); i += width) {
                std::reverse(out.begin() + static_cast<std::ptrdiff_t>(i),
                             out.begin() + static_cast<std::ptrdiff_t>(i + width));
            }
        }
    }

    // The affine: world_LPS = offset + Σ_i index_i · spacing_i · direction_i; then RAS.
    Affine affine;
    for (int r = 0; r < 3; ++r) {
        const double sign = r < 2 ? -1.0 : 1.0;
        for (int c = 0; c < 3; ++c) affine.m[r * 4 + c] = sign * direction[c][r] * spacing[c];
        affine.m[r * 4 + 3] = sign * offset[r];
    }
    for (double& v : affine.m) v = v == 0 ? 0.0 : v;  // no -0 (negated, or written "-0")
    if (!affine.apply_inverse({0, 0, 0})) {
        f.fail("TransformMatrix", "the direction matrix is singular");
    }
    volume.set_affine(affine);
    volume.set_source(name);
    return volume;
}

}  // namespace fovea::common
