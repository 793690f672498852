#pragma once
// Reading and writing volumes in the formats users have (issue 2, "Volumes in").
//
// Every reader validates what a header claims (dims, type, byte counts) against
// volume_limits and the file's real size before it allocates, and throws FormatError with a
// message that names the file and the field that is wrong. Nothing here prints.

#include <filesystem>
#include <string>

#include "common/volume/volume.hpp"

namespace fovea::common {

/// Loads `spec`: a `phantom:NAME:SIZE` spec (see phantom.hpp), or a path to a NIfTI-1/2
/// (.nii, .nii.gz), NRRD (.nrrd, .nhdr), VolPack (.den), raw (.raw with a JSON sidecar), a
/// multi-page TIFF (.tif, .tiff) or a folder of 2-D slices. Throws FormatError.
Volume load_volume(const std::string& spec);

/// A data set's name: its file name without extensions ("ch2" for "ch2.nii.gz"), or the
/// folder's name for an image stack.
std::string dataset_name(const std::filesystem::path& path);

/// True when `path` has an extension load_volume reads (not checking the content).
bool looks_like_volume(const std::filesystem::path& path);

/// NIfTI-1 or NIfTI-2, .nii or .nii.gz (also .hdr/.img pairs), through nifticlib. The affine is
/// the sform when set, else the qform, else the pixdims.
Volume read_nifti(const std::filesystem::path& path);
/// NRRD (.nrrd attached or .nhdr detached; raw or gzip encoding), through Teem.
Volume read_nrrd(const std::filesystem::path& path);
/// VolPack's .den density file (../shared/DATA.md): 62-byte header, u8 densities.
Volume read_den(const std::filesystem::path& path);
/// Raw samples with a JSON sidecar `NAME.raw.json` or `NAME.json` beside `NAME.raw`. Sidecar keys:
/// "dims" [nx, ny, nz] and "type" ("u8", "u16", "i16", "f32") are required; "spacing"
/// [sx, sy, sz] (default [1, 1, 1]), "endianness" ("little" default, or "big") and "offset"
/// (bytes to skip, default 0) are optional.
Volume read_raw(const std::filesystem::path& path);
/// A folder of same-sized single-channel 2-D images, one z slice each in natural name order,
/// or a multi-page TIFF, one page a slice; through the image module (OpenImageIO).
Volume read_image_stack(const std::filesystem::path& path);

/// Writes by extension: .nrrd (gzip), .nhdr, .nii, .nii.gz. Exact samples, the volume's type,
/// spacing and affine. Throws FormatError on an unknown extension or a write failure.
void write_volume(const Volume& volume, const std::filesystem::path& path);
void write_nrrd(const Volume& volume, const std::filesystem::path& path);
void write_nifti(const Volume& volume, const std::filesystem::path& path);

/// Axis of a slice: 0 = x (a y-z image), 1 = y (x-z), 2 = z (x-y).
/// Writes slice `index` along `axis` as an 8-bit gray image (PNG, or whatever the extension
/// asks of the image module). u8 samples are written as they are; other types are mapped linearly
/// from [lo, hi] to [0, 255] (lo = hi = 0 means the volume's value range). Row 0 is the top:
/// image rows run downward along the second in-plane axis reversed, so +y (or +z) is up.
void write_slice_image(const Volume& volume, int axis, std::int64_t index,
                       const std::filesystem::path& path, double lo = 0, double hi = 0);

}  // namespace fovea::common
