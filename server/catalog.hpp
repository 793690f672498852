#pragma once
// The catalog: which data sets a server offers, by name (issue 3).
//
// A data directory is scanned once, non-recursively: every file (or slice folder) that
// load_volume reads becomes a data set named after its file without extensions. With no
// directory the built-in phantoms are served. Names that a client sends are checked before
// anything is looked up: no path separators, no "..", printable ASCII only, so nothing outside
// the directory is ever opened.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "proto/wire.hpp"

namespace fovea::server {

struct CatalogEntry {
    std::string name;
    proto::DatasetKind kind = proto::DatasetKind::volume;
    /// A path inside the data directory, or a `phantom:NAME:SIZE` spec.
    std::string source;
};

class Catalog {
  public:
    /// Scans `data_dir` (throws common::FormatError when it is not a readable folder). Files
    /// of unknown kinds are ignored; two files with the same name keep the first in sorted
    /// order and `warnings()` says which was dropped.
    static Catalog scan(const std::filesystem::path& data_dir);
    /// The built-in phantoms: `shepp-logan` (256³) and `marschner-lobb` (128³).
    static Catalog phantoms();

    const std::vector<CatalogEntry>& entries() const { return m_entries; }
    const std::vector<std::string>& warnings() const { return m_warnings; }

    /// The entry named `name`, or nullopt.
    const CatalogEntry* find(const std::string& name) const;

  private:
    std::vector<CatalogEntry> m_entries;
    std::vector<std::string> m_warnings;
};

/// The names nearest `wanted` by edit distance (at most `most`, nearest first, ties by name),
/// among those within a third of its length (at least 2 edits): what "did you mean" offers.
std::vector<std::string> closest_names(std::string_view wanted,
                                       const std::vector<std::string>& names,
                                       std::size_t most = 3);

/// Why a client-sent name is refused, or nullopt when it is a plausible data set name.
std::optional<std::string> invalid_name_reason(const std::string& name);

}  // namespace fovea::server
