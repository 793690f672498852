#include "client/io/png_file.hpp"

#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstdio>
#include <string>
#include <system_error>

#include "common/util/errors.hpp"

namespace fovea::client {

namespace {

struct PngErrorState {
    std::jmp_buf jump;
    std::string message;
};

void on_png_error(png_structp png, png_const_charp message) {
    auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
    state->message = message != nullptr ? message : "libpng error";
    std::longjmp(state->jump, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

/// Writes the PNG to an open file; returns "" or libpng's reason. Kept free of C++ objects
/// with destructors, since libpng reports errors by longjmp.
std::string write_rows(std::FILE* file, int width, int height, const std::uint8_t* rgb) {
    PngErrorState state;
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, on_png_error, on_png_warning);
    if (png == nullptr) return "libpng cannot start";
    png_infop info = png_create_info_struct(png);
    if (info == nullptr) {
        png_destroy_write_struct(&png, nullptr);
        return "libpng cannot start";
    }
    if (setjmp(state.jump) != 0) {
        png_destroy_write_struct(&png, &info);
        return state.message;
    }
    png_init_io(png, file);
    // Speed over size: level 1 with the Sub filter writes a 512² frame in a few milliseconds.
    png_set_compression_level(png, Z_BEST_SPEED);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE,
                 PNG_FILTER_TYPE_BASE);
    png_write_info(png, info);
    const std::size_t stride = std::size_t{3} * static_cast<std::size_t>(width);
    for (int y = 0; y < height; ++y) {
        png_write_row(png, rgb + stride * static_cast<std::size_t>(y));
    }
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return "";
}

}  // namespace

void write_png_rgb8(const std::filesystem::path& path, int width, int height,
                    std::span<const std::uint8_t> rgb) {
    const std::string name = path.string();
    if (width <= 0 || height <= 0 ||
        rgb.size() != std::size_t{3} * std::size_t(width) * std::size_t(height)) {
        throw common::FormatError(name + ": cannot write a " + std::to_string(width) + "x" +
                                  std::to_string(height) + " PNG from " +
                                  std::to_string(rgb.size()) + " bytes");
    }
    const std::filesystem::path partial = path.string() + ".partial";
    std::FILE* file = std::fopen(partial.c_str(), "wb");
    if (file == nullptr) {
        throw common::FormatError(name + ": cannot write the image: " +
                                  std::generic_category().message(errno));
    }
    std::string error = write_rows(file, width, height, rgb.data());
    if (std::fclose(file) != 0 && error.empty()) {
        error = std::generic_category().message(errno);
    }
    std::error_code ec;
    if (error.empty()) std::filesystem::rename(partial, path, ec);
    if (!error.empty() || ec) {
        std::filesystem::remove(partial, ec);
        throw common::FormatError(name + ": cannot write the image: " +
                                  (error.empty() ? ec.message() : error));
    }
}

}  // namespace fovea::client
