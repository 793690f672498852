#include "common/util/log_text.hpp"

#include <cstdint>
#include <cstdio>

namespace fovea::common {

namespace {

// Length of the well-formed UTF-8 sequence at text[i] and its code point, or 0 when the
// bytes there are not one (overlong, surrogate, above U+10FFFF, cut short).
std::size_t utf8_sequence(std::string_view text, std::size_t i, char32_t& cp) {
    const auto b = [&](std::size_t k) { return static_cast<unsigned char>(text[i + k]); };
    const unsigned char c = b(0);
    std::size_t n = 0;
    char32_t min = 0;
    if (c >= 0xC2 && c <= 0xDF) {
        n = 2, cp = c & 0x1F, min = 0x80;
    } else if (c >= 0xE0 && c <= 0xEF) {
        n = 3, cp = c & 0x0F, min = 0x800;
    } else if (c >= 0xF0 && c <= 0xF4) {
        n = 4, cp = c & 0x07, min = 0x10000;
    } else {
        return 0;
    }
    if (i + n > text.size()) return 0;
    for (std::size_t k = 1; k < n; ++k) {
        if ((b(k) & 0xC0) != 0x80) return 0;
        cp = (cp << 6) | (b(k) & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
    return n;
}

// Code points a terminal does not show as themselves: they could reorder or hide the text
// around them.
bool invisible(char32_t cp) {
    return (cp >= 0x80 && cp <= 0x9F) || (cp >= 0x200B && cp <= 0x200F) ||
           (cp >= 0x2028 && cp <= 0x202E) || (cp >= 0x2060 && cp <= 0x2069) || cp == 0xFEFF;
}

std::string hex_escape(const char* format, unsigned value) {
    char buffer[16];
    std::snprintf(buffer, sizeof buffer, format, value);
    return buffer;
}

}  // namespace

std::string printable_for_log(std::string_view text, std::size_t max_bytes) {
    std::string out;
    for (std::size_t i = 0; i < text.size();) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        std::string piece;
        std::size_t used = 1;
        if (c == '\\') {
            piece = "\\\\";
        } else if (c == '\n') {
            piece = "\\n";
        } else if (c == '\r') {
            piece = "\\r";
        } else if (c == '\t') {
            piece = "\\t";
        } else if (c < 0x20 || c == 0x7F) {
            piece = hex_escape("\\x%02X", c);
        } else if (c < 0x80) {
            piece = std::string(1, static_cast<char>(c));
        } else {
            char32_t cp = 0;
            used = utf8_sequence(text, i, cp);
            if (used == 0) {
                used = 1;
                piece = hex_escape("\\x%02X", c);
            } else if (invisible(cp)) {
                piece = hex_escape("\\u{%04X}", static_cast<unsigned>(cp));
            } else {
                piece = std::string(text.substr(i, used));
            }
        }
        if (out.size() + piece.size() > max_bytes) {
            out += "…(" + std::to_string(text.size()) + " bytes)";
            return out;
        }
        out += piece;
        i += used;
    }
    return out;
}

}  // namespace fovea::common
