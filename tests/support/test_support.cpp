#include "tests/support/test_support.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <limits>
#include <sstream>

namespace fovea::test {

std::filesystem::path datasets_dir() { return FOVEA_DATASETS_DIR; }
std::filesystem::path test_data_dir() { return FOVEA_TEST_DATA_DIR; }

std::filesystem::path require_dataset(const std::string& file_name) {
    const auto path = datasets_dir() / file_name;
    if (!std::filesystem::exists(path)) {
        ADD_FAILURE() << "real data set " << path
                      << " is missing: run scripts/fetch-datasets.sh (tests never skip it)";
    }
    return path;
}

std::string slurp(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

TempDir::TempDir() {
    static std::atomic<int> counter{0};
    std::random_device rd;
    m_path = std::filesystem::temp_directory_path() /
             ("fovea-test-" + std::to_string(rd()) + "-" + std::to_string(counter++));
    std::filesystem::create_directories(m_path);
}

TempDir::~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(m_path, ec);
}

common::Volume random_volume(const common::Dims3& dims, common::ScalarType type,
                             std::uint32_t seed) {
    common::Volume v(dims, type);
    std::mt19937 rng(seed);
    common::visit_samples(v, [&](auto& samples) {
        using T = typename std::decay_t<decltype(samples)>::value_type;
        if constexpr (std::is_floating_point_v<T>) {
            std::uniform_real_distribution<float> dist(-1000.f, 1000.f);
            for (auto& s : samples) s = dist(rng);
        } else {
            std::uniform_int_distribution<int> dist(std::numeric_limits<T>::min(),
                                                    std::numeric_limits<T>::max());
            for (auto& s : samples) s = static_cast<T>(dist(rng));
        }
    });
    v.set_source("random");
    return v;
}

}  // namespace fovea::test

namespace fovea::common {
void PrintTo(const Volume& v, std::ostream* os) {
    const auto [lo, hi] = v.value_range();
    *os << "Volume " << v.dims()[0] << "x" << v.dims()[1] << "x" << v.dims()[2] << " "
        << to_string(v.type()) << " range [" << lo << ", " << hi << "]";
}
}  // namespace fovea::common
