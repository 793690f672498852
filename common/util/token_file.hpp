#pragma once
// The access token of PROTOCOL.md §3.1, read from a file by the server and by the clients.

#include <string>

namespace fovea::common {

/// The token in `path`: the file's first line, without its line end (LF, CR LF or a lone
/// CR), so a file written on any system gives the same token on both sides. Throws
/// UsageError naming `flag` and the file when it cannot be read, when the token is empty, or
/// when it is longer than 4096 bytes (a protocol string's limit).
std::string read_token_file(const std::string& path, const std::string& flag = "--token-file");

}  // namespace fovea::common
