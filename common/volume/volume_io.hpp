#pragma once
// Reading and writing volumes in the formats users have (issue 2, "Volumes in").
//
// Every reader validates what a header claims (dims, type, byte counts) against
// volume_limits and the file's real size before it allocates, and throws FormatError with a
// message that names the file and the field that is wrong. Nothing here prints.

#include <filesystem>
#include <optional>
#include <string>

#include "common/volume/volume.hpp"

namespace fovea::common {

/// Loads `spec`: a `phantom:NAME:SIZE` spec (see phantom.hpp), or a path to a NIfTI-1/2
/// (.nii, .nii.gz), NRRD (.nrrd, .nhdr), MetaImage (.mha, .mhd), VolPack (.den), raw (.raw
/// with a JSON sidecar), a multi-page TIFF (.tif, .tiff), a folder holding one DICOM series
/// (any file with "DICM" at byte 128 makes a folder DICOM) or a folder of 2-D slices.
/// Throws FormatError.
///
/// World frame: every affine maps index to RAS mm (+x toward the patient's right, +y
/// anterior, +z superior), NIfTI's frame. Formats whose world is LPS (DICOM,
/// MetaImage by ITK's convention) have their x and y rows negated on reading.
Volume load_volume(const std::string& spec);

/// A data set's name: its file name without extensions ("ch2" for "ch2.nii.gz"), or the
/// folder's name for an image stack or a DICOM series.
std::string dataset_name(const std::filesystem::path& path);

/// True when `path` has an extension load_volume reads (not checking the content), and is not
/// the data half of a pair: an Analyze/NIfTI .img, or NAME.raw beside NAME.mhd.
bool looks_like_volume(const std::filesystem::path& path);
/// True when the folder `path` holds something load_volume reads as one volume: a 2-D image
/// slice (by extension) or a DICOM file (by its magic). Reads at most 132 bytes per file.
bool looks_like_volume_folder(const std::filesystem::path& path);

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
/// A folder's spacing and placement come from an optional JSON sidecar `volume.json` inside
/// it (inside, not beside: a data directory's .json files are taken as maps). Keys, all
/// optional, any other key refused: "spacing" [sx, sy, sz] mm (each > 0; default [1, 1, 1]),
/// "origin" [x, y, z], the RAS mm position of voxel (0, 0, 0) (default [0, 0, 0]), or instead
/// of both "affine", the 3x4 index → RAS mm matrix as 3 rows of 4 numbers (the spacing is then
/// its column lengths; with "spacing" too, the two must agree).
Volume read_image_stack(const std::filesystem::path& path);
/// True when the file name's extension makes it a slice of a folder image stack (.png, .tif,
/// .tiff, .pgm, .pnm, .bmp, .jpg, .jpeg, .exr; any case), not a hidden file.
bool is_slice_image_name(const std::filesystem::path& path);
/// A folder holding one DICOM series (files with or without .dcm), through GDCM; any transfer
/// syntax GDCM decodes. Slices are ordered by position along the slice normal
/// (ImagePositionPatient · (row × column direction)), never by file name or InstanceNumber;
/// the gaps must agree with their median to 1 %. Spacing: PixelSpacing in-plane, the gap
/// across (SliceThickness, else 1, for one slice). The affine is built from
/// ImageOrientationPatient and the first slice's position, LPS turned to RAS. Each slice's
/// RescaleSlope/RescaleIntercept is applied: the type stays an integer type (u8 for 8-bit
/// data that fits, u16, i16) when slopes and intercepts are integers and the values fit,
/// else f32. Refused with FormatError: several series (each named with its description, UID
/// and file count), differing rows/columns/orientation/spacing/pixel format, duplicate or
/// missing positions, multi-frame or colour images, a folder with no DICOM image.
Volume read_dicom_series(const std::filesystem::path& path);
/// True when the file starts with DICOM Part 10's preamble ("DICM" at byte 128).
bool is_dicom_file(const std::filesystem::path& path);
/// True when the folder holds at least one file that is_dicom_file.
bool holds_dicom_files(const std::filesystem::path& folder);
/// MetaImage (ITK's .mha with the data attached, .mhd with ElementDataFile beside it).
/// ObjectType Image, NDims 3 (or 2: one slice), ElementNumberOfChannels 1; ElementType
/// MET_UCHAR (u8), MET_CHAR (widened to i16), MET_USHORT (u16), MET_SHORT (i16), MET_FLOAT
/// (f32), any other refused by name; BinaryDataByteOrderMSB; HeaderSize (-1: the data ends
/// the file); CompressedData (zlib, as MetaIO writes) with or without CompressedDataSize;
/// ElementDataFile LOCAL or one file relative to the header (LIST and patterns refused).
/// The affine is ElementSpacing, TransformMatrix (alias Rotation, Orientation: row i is index
/// axis i's direction) and Offset (alias Position, Origin) in ITK's LPS world, turned to RAS.
/// AnatomicalOrientation is informational and ignored, as ITK's own reader does.
Volume read_metaimage(const std::filesystem::path& path);
/// The data file a MetaImage header names (ElementDataFile, relative to the header), or
/// nullopt when the data is attached (LOCAL). Throws FormatError on an unreadable header.
std::optional<std::filesystem::path> metaimage_data_file(const std::filesystem::path& path);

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
