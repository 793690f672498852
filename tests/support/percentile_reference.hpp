#pragma once
// The brute-force reference for common::value_percentiles: copy the finite samples, sort
// them, take the nearest rank by its definition (computed here again, in long double, not
// through common::nearest_rank).

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "common/volume/volume.hpp"

namespace fovea::test {

inline std::pair<double, double> sorted_percentiles(const common::Volume& v, double lo, double hi) {
    std::vector<double> values;
    common::visit_samples(v, [&](const auto& s) {
        for (auto x : s) {
            if (std::isfinite(double(x))) values.push_back(double(x));
        }
    });
    if (values.empty()) return {0.0, 0.0};
    std::sort(values.begin(), values.end());
    const auto at = [&](double p) {
        // Whole percents in integers, so 1 % of 100 is rank 1 exactly.
        long double k = std::ceil((long double)p * values.size() / 100.0L);
        if (p == std::floor(p)) {
            k = (long double)((static_cast<unsigned long long>(p) * values.size() + 99) / 100);
        }
        const auto rank = std::clamp<std::size_t>(std::size_t(k), 1, values.size());
        return values[rank - 1];
    };
    return {at(lo), at(hi)};
}

}  // namespace fovea::test
