// NRRD through Teem: .nrrd (header and data in one file) and .nhdr (detached data), any
// encoding Teem reads; we write gzip (.nrrd) or raw (.nhdr).
//
// Reading is in two steps so that no header field sizes an allocation before it is checked:
// the header alone (skipData, with the data file kept open at the first sample), validated
// against volume_limits and the bytes left in the data file, then the samples. A gzip stream
// is also read to its end with zlib first, because Teem stops once it has its bytes and so
// never sees a corrupt stream's CRC.
#include <teem/nrrd.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::common {
namespace {

// Deflate and bzip2 cannot shrink data by more than about 1032:1; a header claiming more
// samples than that from what is left of the file is refused before Teem allocates them.
constexpr std::uintmax_t max_compression_ratio = 1100;

struct NrrdNuke {
    void operator()(Nrrd* nrrd) const { nrrdNuke(nrrd); }
};
struct NrrdNixer {
    void operator()(Nrrd* nrrd) const { nrrdNix(nrrd); }
};
struct IoStateNix {
    void operator()(NrrdIoState* nio) const {
        if (nio->dataFile != nullptr) {
            std::fclose(nio->dataFile);
            nio->dataFile = nullptr;
        }
        nrrdIoStateNix(nio);
    }
};
using OwnedNrrd = std::unique_ptr<Nrrd, NrrdNuke>;
using WrappedNrrd = std::unique_ptr<Nrrd, NrrdNixer>;
using OwnedIoState = std::unique_ptr<NrrdIoState, IoStateNix>;

/// Teem's accumulated error text for the NRRD library, cleared as it is read.
std::string biff_message() {
    char* err = biffGetDone(NRRD);
    if (err == nullptr) return "unknown Teem error";
    std::string text(err);
    std::free(err);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    // Teem stacks one line per call level; one line reads better in our messages.
    for (char& c : text) {
        if (c == '\n') c = ';';
    }
    return text;
}

std::optional<ScalarType> scalar_type_of(int type) {
    switch (type) {
        case nrrdTypeUChar:
            return ScalarType::u8;
        case nrrdTypeUShort:
            return ScalarType::u16;
        case nrrdTypeShort:
            return ScalarType::i16;
        case nrrdTypeFloat:
            return ScalarType::f32;
        default:
            return std::nullopt;
    }
}

int nrrd_type_of(ScalarType type) {
    switch (type) {
        case ScalarType::u8:
            return nrrdTypeUChar;
        case ScalarType::u16:
            return nrrdTypeUShort;
        case ScalarType::i16:
            return nrrdTypeShort;
        case ScalarType::f32:
            return nrrdTypeFloat;
    }
    return nrrdTypeUnknown;
}

/// Bytes from the open data file's position to its end; nullopt when that cannot be told
/// (a pipe, or an error).
std::optional<std::uintmax_t> bytes_left(std::FILE* file) {
    if (file == nullptr) return std::nullopt;
    const long here = std::ftell(file);
    if (here < 0 || std::fseek(file, 0, SEEK_END) != 0) return std::nullopt;
    const long end = std::ftell(file);
    std::fseek(file, here, SEEK_SET);
    if (end < here) return std::nullopt;
    return static_cast<std::uintmax_t>(end - here);
}

/// Reads the gzip stream that starts at `file`'s position to its end; false (with zlib's
/// reason) when it is corrupt, cut short or holds fewer than `expected` bytes.
bool gzip_stream_is_intact(std::FILE* file, std::uintmax_t expected, std::string& why) {
    const long start = std::ftell(file);
    const int fd = start < 0 ? -1 : ::dup(fileno(file));
    if (fd < 0 || ::lseek(fd, start, SEEK_SET) < 0) {
        if (fd >= 0) ::close(fd);
        why = "cannot reopen the data";
        return false;
    }
    gzFile gz = gzdopen(fd, "rb");
    if (gz == nullptr) {
        ::close(fd);
        why = "cannot open the gzip stream";
        return false;
    }
    std::vector<char> buffer(1 << 20);
    std::uintmax_t total = 0;
    int got = 0;
    while ((got = gzread(gz, buffer.data(), static_cast<unsigned>(buffer.size()))) > 0) {
        total += static_cast<std::uintmax_t>(got);
    }
    int code = Z_OK;
    const char* message = gzerror(gz, &code);
    bool ok = got == 0 && code == Z_OK;
    if (!ok) {
        why = message != nullptr ? message : "unknown zlib error";
    } else if (total < expected) {
        ok = false;
        why =
            std::to_string(total) + " bytes decompressed, " + std::to_string(expected) + " needed";
    }
    gzclose(gz);
    return ok;
}

/// Teem reads whatever it recognises (plain-text tables, PNM, VTK) through the same call, and
/// its text reader leaks on malformed input; a .nrrd or .nhdr file starts with NRRD000n.
void require_nrrd_magic(const std::string& name) {
    char magic[8] = {};
    if (std::FILE* f = std::fopen(name.c_str(), "rb")) {
        const std::size_t got = std::fread(magic, 1, sizeof magic, f);
        std::fclose(f);
        if (got == sizeof magic && std::memcmp(magic, "NRRD000", 7) == 0 && magic[7] >= '1' &&
            magic[7] <= '9') {
            return;
        }
    } else {
        throw FormatError(name + ": cannot open: " + std::strerror(errno));
    }
    throw FormatError(name + ": not a NRRD file: it does not begin with the magic NRRD0001 to "
                             "NRRD0009 (header)");
}

}  // namespace

Volume read_nrrd(const std::filesystem::path& path) {
    const std::string name = path.string();
    if (!std::filesystem::exists(path)) throw FormatError(name + ": no such file");
    require_nrrd_magic(name);

    // Step 1: the header, with the data file left open at the first sample.
    OwnedNrrd header(nrrdNew());
    {
        OwnedIoState nio(nrrdIoStateNew());
        nio->skipData = AIR_TRUE;
        nio->keepNrrdDataFileOpen = AIR_TRUE;
        if (nrrdLoad(header.get(), name.c_str(), nio.get()) != 0) {
            throw FormatError(name + ": cannot read the NRRD header: " + biff_message() +
                              " (header)");
        }

        // A 4-D file whose first axis has size 1 (a one-component "vector") is a 3-D volume.
        const unsigned dim = header->dim;
        const unsigned first = dim == 4 && header->axis[0].size == 1 ? 1 : 0;
        if (dim - first != 3) {
            throw FormatError(name + ": " + std::to_string(dim) +
                              " dimensions, expected 3 (or 4 with the first axis of size 1) "
                              "(dimension)");
        }
        Dims3 dims{};
        for (int i = 0; i < 3; ++i) {
            // Teem's sizes are size_t; anything past the side limit is refused as it stands.
            const std::size_t size = header->axis[first + i].size;
            if (size > static_cast<std::size_t>(volume_limits::max_side)) {
                throw FormatError(name + " (sizes): dimension " + "xyz"[i] + " = " +
                                  std::to_string(size) + " is outside [1, " +
                                  std::to_string(volume_limits::max_side) + "]");
            }
            dims[i] = static_cast<std::int64_t>(size);
        }
        check_dims(dims, name + " (sizes)");

        const auto type = scalar_type_of(header->type);
        if (!type) {
            throw FormatError(name + ": unsupported type " +
                              std::string(airEnumStr(nrrdType, header->type)) +
                              ", expected uchar, ushort, short or float (type)");
        }

        // The data must fit in what is left of the (single) data file.
        const auto data_bytes =
            static_cast<std::uintmax_t>(voxel_count(dims)) * bytes_per_sample(*type);
        const bool one_file = nio->dataFNArr == nullptr || nio->dataFNArr->len <= 1;
        const auto left = bytes_left(nio->dataFile);
        if (one_file && left) {
            if (nio->encoding == nrrdEncodingRaw && *left < data_bytes) {
                throw FormatError(name + ": truncated: " + std::to_string(*left) +
                                  " bytes of raw data, the header needs " +
                                  std::to_string(data_bytes) + " (sizes)");
            }
            if (nio->encoding->isCompression &&
                data_bytes > *left * max_compression_ratio + (1u << 20)) {
                throw FormatError(name + ": truncated: " + std::to_string(*left) +
                                  " compressed bytes cannot hold the " +
                                  std::to_string(data_bytes) + " bytes the header claims (sizes)");
            }
            std::string why;
            if (nio->encoding == nrrdEncodingGzip &&
                !gzip_stream_is_intact(nio->dataFile, data_bytes, why)) {
                throw FormatError(name + ": corrupt or truncated gzip data: " + why + " (data)");
            }
        }
    }

    // Step 2: the samples, now that the sizes are known to be sane.
    OwnedNrrd nrrd(nrrdNew());
    if (nrrdLoad(nrrd.get(), name.c_str(), nullptr) != 0) {
        throw FormatError(name + ": cannot read the NRRD data (truncated or corrupt): " +
                          biff_message() + " (data)");
    }
    const unsigned first = nrrd->dim == 4 ? 1 : 0;
    FOVEA_CHECK(nrrd->dim - first == 3);
    Dims3 dims{};
    for (int i = 0; i < 3; ++i) dims[i] = static_cast<std::int64_t>(nrrd->axis[first + i].size);
    check_dims(dims, name + " (sizes)");
    const auto type = scalar_type_of(nrrd->type);
    if (!type) throw FormatError(name + ": the type changed between two reads (type)");

    // Spacing: the axis spacing when given, else the length of the space direction.
    Vec3 spacing{1, 1, 1};
    const bool has_directions = nrrd->spaceDim == 3;
    for (int i = 0; i < 3; ++i) {
        const NrrdAxisInfo& axis = nrrd->axis[first + i];
        if (AIR_EXISTS(axis.spacing) && axis.spacing != 0) {
            spacing[i] = std::abs(axis.spacing);
        } else if (nrrd->spaceDim > 0 && nrrdSpaceVecExists(nrrd->spaceDim, axis.spaceDirection)) {
            double norm2 = 0;
            for (unsigned j = 0; j < nrrd->spaceDim; ++j) {
                norm2 += axis.spaceDirection[j] * axis.spaceDirection[j];
            }
            if (norm2 > 0) spacing[i] = std::sqrt(norm2);
        }
        if (!std::isfinite(spacing[i]) || !(spacing[i] > 0)) {
            throw FormatError(name + ": axis " + std::to_string(i) + " spacing " +
                              std::to_string(spacing[i]) + " is not a positive number (spacings)");
        }
    }

    Volume volume(dims, *type, spacing);
    std::memcpy(volume.bytes().data(), nrrd->data, volume.bytes().size());

    // Affine: the space directions as columns and the space origin, when a 3-D space is given.
    Affine affine = Affine::from_spacing(spacing);
    if (has_directions) {
        bool complete = true;
        for (int i = 0; i < 3; ++i) {
            const NrrdAxisInfo& axis = nrrd->axis[first + i];
            if (!nrrdSpaceVecExists(3, axis.spaceDirection)) {
                complete = false;
                break;
            }
            for (int r = 0; r < 3; ++r) affine.m[r * 4 + i] = axis.spaceDirection[r];
        }
        if (!complete) affine = Affine::from_spacing(spacing);
        if (nrrdSpaceVecExists(3, nrrd->spaceOrigin)) {
            for (int r = 0; r < 3; ++r) affine.m[r * 4 + 3] = nrrd->spaceOrigin[r];
        }
        // fovea's world is RAS (NIfTI's): an LPS file's x and y, an LAS file's x, point the
        // other way. scanner-xyz is the scanner's frame, which DICOM's patient frame (LPS)
        // inherited; a bare 3-D space without a name is taken as it is.
        bool flip_x = false, flip_y = false;
        switch (nrrd->space) {
            case nrrdSpaceLeftPosteriorSuperior:
            case nrrdSpaceScannerXYZ:
                flip_x = flip_y = true;
                break;
            case nrrdSpaceLeftAnteriorSuperior:
                flip_x = true;
                break;
            default:
                break;
        }
        for (int c = 0; c < 4; ++c) {
            if (flip_x) affine.m[c] = -affine.m[c];
            if (flip_y) affine.m[4 + c] = -affine.m[4 + c];
        }
    }
    volume.set_affine(affine);
    volume.set_source(name);
    return volume;
}

void write_nrrd(const Volume& volume, const std::filesystem::path& path) {
    const std::string name = path.string();
    const auto& d = volume.dims();
    WrappedNrrd nrrd(nrrdNew());
    // Teem only reads the samples while saving; the wrapper is nixed, never nuked.
    void* data = const_cast<std::byte*>(volume.bytes().data());
    if (nrrdWrap_va(nrrd.get(), data, nrrd_type_of(volume.type()), 3,
                    static_cast<std::size_t>(d[0]), static_cast<std::size_t>(d[1]),
                    static_cast<std::size_t>(d[2])) != 0) {
        throw FormatError(name + ": cannot describe the volume to Teem: " + biff_message());
    }

    // Space directions (the affine's columns) and origin, which carry the spacing too, in
    // left-posterior-superior: the frame ITK and 3D Slicer write and assume. The affine is RAS,
    // so x and y change sign.
    if (nrrdSpaceSet(nrrd.get(), nrrdSpaceLeftPosteriorSuperior) != 0) {
        throw FormatError(name + ": cannot set the NRRD space: " + biff_message());
    }
    const auto& m = volume.affine().m;
    const double lps[3] = {-1, -1, 1};
    for (int i = 0; i < 3; ++i) {
        // "+ 0.0" keeps a negated zero from being written as "-0".
        for (int r = 0; r < 3; ++r) {
            nrrd->axis[i].spaceDirection[r] = lps[r] * m[r * 4 + i] + 0.0;
        }
        nrrd->axis[i].kind = nrrdKindSpace;
        nrrd->spaceOrigin[i] = lps[i] * m[i * 4 + 3] + 0.0;
    }

    OwnedIoState nio(nrrdIoStateNew());
    const bool detached = path.extension() == ".nhdr";
    if (!detached && !nrrdEncodingGzip->available()) {
        throw FormatError(name + ": this Teem has no gzip encoding");
    }
    nio->encoding = detached ? nrrdEncodingRaw : nrrdEncodingGzip;
    if (nrrdSave(name.c_str(), nrrd.get(), nio.get()) != 0) {
        throw FormatError(name + ": cannot write the NRRD file: " + biff_message());
    }
}

}  // namespace fovea::common
