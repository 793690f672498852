// Every volume reader on arbitrary file contents: the first byte picks the format (NIfTI,
// gzipped NIfTI, NRRD with its data attached, VolPack .den, MetaImage .mha); the rest is the
// file. Readers
// must refuse with an error, and never allocate by a header's numbers beyond what the file
// holds.
#include <nifti2_io.h>

#include "common/volume/volume_io.hpp"
#include "tests/fuzz/fuzz_support.hpp"

// nifticlib prints every refusal on stderr; our reader's own message is what counts, and the
// printing would cost most of the run.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
    nifti_set_debug_level(0);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fovea;
    fuzz::InputReader in(data, size);
    static const char* const extensions[] = {".nii", ".nii.gz", ".nrrd", ".den", ".mha"};
    const int format = in.take<std::uint8_t>() % 5;
    const auto path = fuzz::write_temp(in.rest(), extensions[format]);
    try {
        switch (format) {
            case 0:
            case 1:
                common::read_nifti(path);
                break;
            case 2:
                common::read_nrrd(path);
                break;
            case 3:
                common::read_den(path);
                break;
            default:
                common::read_metaimage(path);
        }
    } catch (const std::exception&) {
    }
    return 0;
}
