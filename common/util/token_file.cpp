#include "common/util/token_file.hpp"

#include <fstream>
#include <iterator>

#include "common/util/errors.hpp"

namespace fovea::common {

std::string read_token_file(const std::string& path, const std::string& flag) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw UsageError(flag + " " + path + ": cannot read the file");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw UsageError(flag + " " + path + ": cannot read the file");
    const auto end = text.find_first_of("\r\n");
    if (end != std::string::npos) text.resize(end);
    if (text.empty()) throw UsageError(flag + " " + path + ": the file holds no token");
    if (text.size() > 4096) {
        throw UsageError(flag + " " + path + ": the token is longer than 4096 bytes");
    }
    return text;
}

}  // namespace fovea::common
