#pragma once
// Shared fixtures for the tests: where the data lives, small generated volumes, temp folders.

#include <filesystem>
#include <random>
#include <string>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/volume.hpp"
#include "common/wavelet/wavelet_volume.hpp"

namespace fovea::test {

/// `datasets/` of the checkout (filled by scripts/fetch-datasets.sh).
std::filesystem::path datasets_dir();
/// `tests/data/` of the checkout (small files committed with the tests).
std::filesystem::path test_data_dir();
/// Path of a fetched data set file; the calling test FAILS (never skips) when it is missing,
/// with a message that names scripts/fetch-datasets.sh.
std::filesystem::path require_dataset(const std::string& file_name);

/// The whole file as bytes in a string (empty when it cannot be read).
std::string slurp(const std::filesystem::path& path);

/// A fresh empty folder under the system temp dir, removed when the object dies.
class TempDir {
  public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::filesystem::path& path() const { return m_path; }
    std::filesystem::path operator/(const std::string& name) const { return m_path / name; }

  private:
    std::filesystem::path m_path;
};

/// A volume of the given dims and type filled with seeded uniform noise over the type's full
/// range (f32: [-1000, 1000]).
common::Volume random_volume(const common::Dims3& dims, common::ScalarType type,
                             std::uint32_t seed = 1);

/// The rate-r set about `voxel` as the scheduler streams it (parents first), with details.
template <common::Coefficient C>
common::NodeSet<C> rate_set(const common::WaveletVolume<C>& wv, const common::Position3& voxel,
                            double rate) {
    common::FovealScheduler<3> s(common::volume_level_grid(wv.layout()),
                                 common::fovea_from_voxel(voxel), rate);
    std::vector<common::ScheduledNode<3>> order;
    while (s.next(order, 1 << 16) > 0) {
    }
    common::NodeSet<C> set;
    set.reserve(order.size());
    for (const auto& n : order) set.insert({n.level, n.position}, wv.node({n.level, n.position}));
    return set;
}

}  // namespace fovea::test

namespace fovea::common {
/// gtest printer: a volume's dims, type and the first differing-friendly summary.
void PrintTo(const Volume& v, std::ostream* os);
}  // namespace fovea::common
