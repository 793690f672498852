#include "common/image/image_codec.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "common/util/errors.hpp"

namespace fovea::common {

namespace {

constexpr const char* module_file = "libfovea_image_oiio.so";

std::vector<std::string> module_candidates() {
    std::vector<std::string> paths;
    // An explicit choice is the only one tried, so a wrong one is reported, not passed over.
    if (const char* env = std::getenv("FOVEA_IMAGE_MODULE"); env != nullptr && *env != '\0') {
        return {env};
    }
    std::error_code ec;
    const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) paths.push_back((exe.parent_path() / module_file).string());
#ifdef FOVEA_IMAGE_MODULE_PATH
    paths.emplace_back(FOVEA_IMAGE_MODULE_PATH);
#endif
    return paths;
}

const ImageCodec& load() {
    std::string tried;
    for (const std::string& path : module_candidates()) {
        if (!std::filesystem::exists(path)) {
            tried += "\n  " + path + ": no such file";
            continue;
        }
        void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (handle == nullptr) {
            const char* why = dlerror();
            tried += "\n  " + path + ": " + (why != nullptr ? why : "cannot be loaded");
            continue;
        }
        // Never closed: the codec lives as long as the process.
        using Entry = const ImageCodec* (*)();
        const auto entry = reinterpret_cast<Entry>(dlsym(handle, "fovea_image_codec_v1"));
        if (entry == nullptr) {
            tried += "\n  " + path + ": has no fovea_image_codec_v1";
            continue;
        }
        return *entry();
    }
    throw FormatError("cannot load the image module (" + std::string(module_file) +
                      ", OpenImageIO) that reads and writes image files; tried:" + tried);
}

}  // namespace

const ImageCodec& image_codec() {
    static const ImageCodec& codec = load();
    return codec;
}

}  // namespace fovea::common
