#pragma once
// Text a peer sent, made safe for the server's log (issue 10): a client name or a data set
// name must not be able to forge log lines, move a terminal's cursor or hide behind bidi
// controls, nor fill the log.

#include <cstddef>
#include <string>
#include <string_view>

namespace fovea::common {

/// Longest escaped text printable_for_log() returns by default, in bytes, before its marker.
inline constexpr std::size_t log_text_max_bytes = 96;

/// `text` as one printable log fragment: ASCII controls (0x00–0x1F, 0x7F) become \n, \r, \t
/// or \xNN; a backslash becomes \\; bytes that are not well-formed UTF-8 become \xNN; the C1
/// controls (U+0080–U+009F) and the invisible format and bidi controls (U+200B–U+200F,
/// U+2028–U+202E, U+2060–U+2069, U+FEFF) become \u{XXXX}; other printable UTF-8 is kept. When
/// the result would pass `max_bytes`, it is cut at a character boundary and "…(N bytes)"
/// names the whole input's length. Thread safe (pure).
std::string printable_for_log(std::string_view text, std::size_t max_bytes = log_text_max_bytes);

}  // namespace fovea::common
