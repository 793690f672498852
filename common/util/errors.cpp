#include "common/util/errors.hpp"

namespace fovea::common {

void fail_check(const char* expression, const char* file, int line) {
    throw InvariantError(std::string("invariant failed: ") + expression + " at " + file + ":" +
                         std::to_string(line));
}

}  // namespace fovea::common
