#include "server/catalog.hpp"

#include <algorithm>
#include <set>

#include "common/geo/map_data.hpp"
#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::server {

namespace fs = std::filesystem;

Catalog Catalog::scan(const fs::path& data_dir) {
    std::error_code ec;
    if (!fs::is_directory(data_dir, ec)) {
        throw common::FormatError(data_dir.string() + ": not a readable data directory");
    }
    std::vector<fs::path> paths;
    for (const auto& item : fs::directory_iterator(data_dir, ec)) paths.push_back(item.path());
    if (ec) throw common::FormatError(data_dir.string() + ": cannot list: " + ec.message());
    std::sort(paths.begin(), paths.end());

    Catalog catalog;
    std::set<std::string> seen;
    for (const auto& path : paths) {
        const bool stack = fs::is_directory(path, ec);
        const bool volume = !stack && common::looks_like_volume(path);
        const bool map = !stack && !volume && common::geo::looks_like_map(path);
        if (!stack && !volume && !map) continue;
        // A folder counts only when it holds image slices or a DICOM series.
        if (stack && !common::looks_like_volume_folder(path)) continue;
        const std::string name = common::dataset_name(path);
        if (invalid_name_reason(name)) {
            catalog.m_warnings.push_back(path.string() + ": skipped, its name '" + name +
                                         "' is not a valid data set name");
            continue;
        }
        if (!seen.insert(name).second) {
            catalog.m_warnings.push_back(path.string() + ": skipped, the name '" + name +
                                         "' is already taken by an earlier file");
            continue;
        }
        catalog.m_entries.push_back(
            {name, map ? proto::DatasetKind::map : proto::DatasetKind::volume, path.string()});
    }
    return catalog;
}

Catalog Catalog::phantoms() {
    Catalog catalog;
    catalog.m_entries.push_back(
        {"shepp-logan", proto::DatasetKind::volume, "phantom:shepp-logan:256"});
    catalog.m_entries.push_back(
        {"marschner-lobb", proto::DatasetKind::volume, "phantom:marschner-lobb:128"});
    return catalog;
}

const CatalogEntry* Catalog::find(const std::string& name) const {
    for (const auto& e : m_entries) {
        if (e.name == name) return &e;
    }
    return nullptr;
}

std::optional<std::string> invalid_name_reason(const std::string& name) {
    if (name.empty()) return "the name is empty";
    if (name.size() > 255) return "the name is longer than 255 bytes";
    if (name.find('/') != std::string::npos || name.find('\\') != std::string::npos) {
        return "the name contains a path separator";
    }
    if (name.find("..") != std::string::npos) return "the name contains '..'";
    for (unsigned char c : name) {
        if (c < 0x20 || c > 0x7e) return "the name contains a non-printable byte";
    }
    return std::nullopt;
}

std::vector<std::string> closest_names(std::string_view wanted,
                                       const std::vector<std::string>& names, std::size_t most) {
    // Levenshtein distance, one row at a time: names are short and few.
    auto distance = [&](std::string_view name) {
        std::vector<std::size_t> row(name.size() + 1);
        for (std::size_t j = 0; j <= name.size(); ++j) row[j] = j;
        for (std::size_t i = 1; i <= wanted.size(); ++i) {
            std::size_t diagonal = row[0];
            row[0] = i;
            for (std::size_t j = 1; j <= name.size(); ++j) {
                const std::size_t above = row[j];
                row[j] = std::min({row[j] + 1, row[j - 1] + 1,
                                   diagonal + (wanted[i - 1] == name[j - 1] ? 0 : 1)});
                diagonal = above;
            }
        }
        return row[name.size()];
    };
    const std::size_t limit = std::max<std::size_t>(2, wanted.size() / 3);
    std::vector<std::pair<std::size_t, std::string>> near;
    for (const std::string& name : names) {
        const std::size_t d = distance(name);
        if (d <= limit) near.emplace_back(d, name);
    }
    std::sort(near.begin(), near.end());
    std::vector<std::string> out;
    for (std::size_t i = 0; i < near.size() && i < most; ++i) out.push_back(near[i].second);
    return out;
}

}  // namespace fovea::server
