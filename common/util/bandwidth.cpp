#include "common/util/bandwidth.hpp"

#include <cmath>

#include "common/util/errors.hpp"

namespace fovea::common {

std::uint64_t parse_bandwidth_bps(const std::string& text) {
    std::size_t used = 0;
    double value = 0;
    try {
        value = std::stod(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    std::string unit = text.substr(used);
    const auto bad = [&] {
        return UsageError("bandwidth '" + text +
                          "': expected a number with an optional unit k, M, G (bits/s) "
                          "or kB/s, MB/s, GB/s (bytes/s), e.g. 100M");
    };
    if (used == 0 || !std::isfinite(value) || value < 0) throw bad();
    double factor = 1;
    bool bytes = false;
    if (unit.ends_with("B/s")) {
        bytes = true;
        unit.resize(unit.size() - 3);
    } else if (unit.ends_with("bit/s")) {
        unit.resize(unit.size() - 5);
    } else if (unit.ends_with("bps")) {
        unit.resize(unit.size() - 3);
    }
    if (unit == "k" || unit == "K") {
        factor = 1e3;
    } else if (unit == "M") {
        factor = 1e6;
    } else if (unit == "G") {
        factor = 1e9;
    } else if (!unit.empty()) {
        throw bad();
    }
    const double bps = value * factor * (bytes ? 8 : 1);
    if (bps > 1e15) throw bad();
    return static_cast<std::uint64_t>(std::llround(bps));
}

}  // namespace fovea::common
