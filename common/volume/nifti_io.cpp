// NIfTI-1 and NIfTI-2 through nifticlib's nifti2 library (which reads both versions).
//
// Reading is in two steps so that no header field sizes an allocation before it is checked:
// the header alone (read_data = 0), validated against volume_limits and the file's size, then
// the samples (nifti_image_load), which nifticlib allocates. A .nii.gz is also checked end to
// end with zlib, because nifticlib stops reading once it has its bytes and so never sees a
// corrupt stream's CRC.
#include <dlfcn.h>
#include <nifti2_io.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::common {
namespace {

// Deflate cannot shrink data by more than about 1032:1; a header claiming more samples than
// that from its compressed size is refused before nifticlib allocates them.
constexpr std::uintmax_t max_deflate_ratio = 1100;

struct NiftiDeleter {
    void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};
using NiftiPtr = std::unique_ptr<nifti_image, NiftiDeleter>;

/// Checks that nifticlib's calls reach libnifti2, and keeps nifticlib quiet (our exceptions
/// say what failed; its stderr lines would only repeat it out of order).
///
/// libniftiio (NIfTI-1 only) exports the same function names with a different nifti_image
/// layout; linked ahead of libnifti2 it silently takes the calls and fills our struct with
/// garbage. Where the symbol resolved is asked of the dynamic linker once.
void prepare_nifticlib() {
    static const bool nifti1_library_bound = [] {
        Dl_info info{};
        const bool from_niftiio = dladdr(reinterpret_cast<void*>(&nifti_image_read), &info) != 0 &&
                                  info.dli_fname != nullptr &&
                                  std::strstr(info.dli_fname, "libniftiio") != nullptr;
        nifti_set_debug_level(0);
        return from_niftiio;
    }();
    if (nifti1_library_bound) {
        throw InvariantError(
            "nifticlib's NIfTI-1 library (libniftiio) is linked ahead of libnifti2 and takes "
            "its calls; link NIFTI::nifti2 only");
    }
}

std::optional<ScalarType> scalar_type_of(int datatype) {
    switch (datatype) {
        case DT_UINT8:
            return ScalarType::u8;
        case DT_UINT16:
            return ScalarType::u16;
        case DT_INT16:
            return ScalarType::i16;
        case DT_FLOAT32:
            return ScalarType::f32;
        default:
            return std::nullopt;
    }
}

int datatype_of(ScalarType type) {
    switch (type) {
        case ScalarType::u8:
            return DT_UINT8;
        case ScalarType::u16:
            return DT_UINT16;
        case ScalarType::i16:
            return DT_INT16;
        case ScalarType::f32:
            return DT_FLOAT32;
    }
    return DT_UNKNOWN;
}

/// Reads a gzip stream to its end; false when zlib finds it corrupt or cut short.
bool gzip_stream_is_intact(const std::string& file, std::string& why) {
    gzFile gz = gzopen(file.c_str(), "rb");
    if (gz == nullptr) {
        why = "cannot open";
        return false;
    }
    // Read only to reach the end and its checksum; nothing is kept, so nothing is zeroed.
    constexpr unsigned buffer_bytes = 1 << 16;
    const auto buffer = std::make_unique_for_overwrite<char[]>(buffer_bytes);
    int got = 0;
    while ((got = gzread(gz, buffer.get(), buffer_bytes)) > 0) {
    }
    int code = Z_OK;
    const char* message = gzerror(gz, &code);
    const bool ok = got == 0 && code == Z_OK;
    if (!ok) why = message != nullptr ? message : "unknown zlib error";
    gzclose(gz);
    return ok;
}

Affine affine_from(const nifti_dmat44& mat) {
    Affine a;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) a.m[r * 4 + c] = mat.m[r][c];
    }
    return a;
}

}  // namespace

Volume read_nifti(const std::filesystem::path& path) {
    prepare_nifticlib();
    const std::string name = path.string();
    if (!std::filesystem::exists(path)) throw FormatError(name + ": no such file");

    // Step 1: the header only.
    NiftiPtr nim(nifti_image_read(name.c_str(), 0));
    if (!nim) {
        throw FormatError(name +
                          ": not a readable NIfTI-1/NIfTI-2 header (bad magic, size or "
                          "dims, or a missing .img) (header)");
    }
    const std::int64_t ndim = nim->dim[0];
    if (ndim < 3 || ndim > 5) {
        throw FormatError(name + ": " + std::to_string(ndim) +
                          " dimensions, expected 3 (or 4-5 with the extra sides 1) (dim[0])");
    }
    for (std::int64_t i = 4; i <= ndim; ++i) {
        if (nim->dim[i] != 1) {
            throw FormatError(name + ": dimension " + std::to_string(i) + " has size " +
                              std::to_string(nim->dim[i]) +
                              ", only single 3-D volumes are read (dim[" + std::to_string(i) +
                              "])");
        }
    }
    const Dims3 dims{nim->dim[1], nim->dim[2], nim->dim[3]};
    check_dims(dims, name + " (dim)");

    const auto type = scalar_type_of(nim->datatype);
    if (!type) {
        std::string type_name = nifti_datatype_to_string(nim->datatype);
        if (type_name.starts_with("NIFTI_TYPE_")) type_name.erase(0, 11);
        throw FormatError(name + ": unsupported datatype " + type_name + " (" +
                          std::to_string(nim->datatype) +
                          "), expected UINT8, UINT16, INT16 or FLOAT32 (datatype)");
    }
    if (static_cast<std::size_t>(nim->nbyper) != bytes_per_sample(*type)) {
        throw FormatError(name + ": " + std::to_string(nim->nbyper) + " bytes per voxel for " +
                          std::string(to_string(*type)) + " (bitpix)");
    }

    // Per the standard, scl_inter only applies when scl_slope is nonzero.
    if (nim->scl_slope != 0 && (nim->scl_slope != 1 || nim->scl_inter != 0)) {
        throw FormatError(name + ": intensity scaling (slope " + std::to_string(nim->scl_slope) +
                          ", intercept " + std::to_string(nim->scl_inter) +
                          ") is not supported: fovea keeps the stored samples exactly "
                          "(scl_slope)");
    }

    Vec3 spacing{};
    for (int i = 0; i < 3; ++i) {
        spacing[i] = std::abs(nim->pixdim[i + 1]);
        if (!(spacing[i] > 0) || !std::isfinite(spacing[i])) {
            throw FormatError(name + ": voxel size " + std::to_string(nim->pixdim[i + 1]) +
                              " is not a positive number (pixdim[" + std::to_string(i + 1) + "])");
        }
    }

    // Step 2: the data file must hold what the header claims.
    const std::string image_file = nim->iname != nullptr ? nim->iname : name;
    std::error_code ec;
    const auto image_size = std::filesystem::file_size(image_file, ec);
    if (ec) throw FormatError(image_file + ": cannot read the image file (" + ec.message() + ")");
    const auto data_bytes =
        static_cast<std::uintmax_t>(voxel_count(dims)) * bytes_per_sample(*type);
    const bool compressed = nifti_is_gzfile(image_file.c_str()) != 0;
    const auto offset = static_cast<std::uintmax_t>(std::max<std::int64_t>(nim->iname_offset, 0));
    if (!compressed && (image_size < offset || image_size - offset < data_bytes)) {
        throw FormatError(name + ": truncated: " + std::to_string(image_size) +
                          " bytes, the header needs " + std::to_string(offset) + " + " +
                          std::to_string(data_bytes) + " (vox_offset, dim)");
    }
    if (compressed && data_bytes > image_size * max_deflate_ratio + (1u << 20)) {
        throw FormatError(name + ": truncated: " + std::to_string(image_size) +
                          " compressed bytes cannot hold the " + std::to_string(data_bytes) +
                          " bytes the header claims (dim)");
    }
    if (compressed) {
        std::string why;
        if (!gzip_stream_is_intact(image_file, why)) {
            throw FormatError(name + ": corrupt or truncated gzip stream: " + why + " (data)");
        }
    }

    // Step 3: the samples.
    if (nifti_image_load(nim.get()) != 0 || nim->data == nullptr) {
        throw FormatError(name + ": failed to read " + std::to_string(data_bytes) +
                          " bytes of samples: the data is truncated or corrupt (data)");
    }
    Volume volume(dims, *type, spacing);
    std::memcpy(volume.bytes().data(), nim->data, data_bytes);

    if (nim->sform_code > 0) {
        volume.set_affine(affine_from(nim->sto_xyz));
    } else if (nim->qform_code > 0) {
        volume.set_affine(affine_from(nim->qto_xyz));
    } else {
        volume.set_affine(Affine::from_spacing(spacing));
    }
    volume.set_source(name);
    return volume;
}

void write_nifti(const Volume& volume, const std::filesystem::path& path) {
    prepare_nifticlib();
    const std::string name = path.string();
    const auto& d = volume.dims();
    const std::int64_t dims[8] = {3, d[0], d[1], d[2], 1, 1, 1, 1};
    NiftiPtr nim(nifti_make_new_nim(dims, datatype_of(volume.type()), 0));
    if (!nim) throw FormatError(name + ": nifticlib could not make a header");

    nim->nifti_type = NIFTI_FTYPE_NIFTI1_1;
    const auto& s = volume.spacing();
    nim->dx = nim->pixdim[1] = s[0];
    nim->dy = nim->pixdim[2] = s[1];
    nim->dz = nim->pixdim[3] = s[2];
    nim->xyz_units = NIFTI_UNITS_MM;
    nim->scl_slope = 0;
    nim->scl_inter = 0;

    // The affine goes in the sform, which carries any 3x4 matrix; the qform stays unset
    // rather than approximating a sheared matrix with a rotation.
    const auto& m = volume.affine().m;
    nifti_dmat44 sto{};
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) sto.m[r][c] = m[r * 4 + c];
    }
    sto.m[3][3] = 1;
    nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
    nim->sto_xyz = sto;
    nim->sto_ijk = nifti_dmat44_inverse(sto);
    nim->qform_code = NIFTI_XFORM_UNKNOWN;

    if (nifti_set_filenames(nim.get(), name.c_str(), 0, 1) != 0) {
        throw FormatError(name + ": not a NIfTI file name (.nii or .nii.gz expected)");
    }
    nifti_set_iname_offset(nim.get(), 1);

    // nifticlib only reads from data; it is borrowed for the write and handed back before free.
    nim->data = const_cast<std::byte*>(volume.bytes().data());
    znzFile fp = nifti_image_write_hdr_img(nim.get(), 3, "wb");
    nim->data = nullptr;
    if (fp == nullptr) throw FormatError(name + ": cannot write the NIfTI file");
    if (znzclose(fp) != 0) throw FormatError(name + ": writing the NIfTI file failed on close");

    const bool compressed = nifti_is_gzfile(name.c_str()) != 0;
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    const auto needed = static_cast<std::uintmax_t>(nim->iname_offset) + volume.bytes().size();
    if (ec || (!compressed && size < needed)) {
        throw FormatError(name + ": the NIfTI file was not written completely");
    }
}

}  // namespace fovea::common
