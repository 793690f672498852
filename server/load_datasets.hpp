#pragma once
// What fovea-server does before it listens: scan the data folder (or take the phantoms) and
// prepare or load each data set through the cache, skipping what cannot be read.

#include <string>

#include "server/server.hpp"

namespace fovea::server {

/// Fills context.catalog, volumes and maps from `data_dir` (empty: the built-in phantoms),
/// preparing through `cache_dir` (empty: no cache) at `levels` (-1: per data set), logging
/// through context.log. One unreadable file is logged and skipped; throws std::runtime_error
/// when nothing at all could be loaded.
void load_datasets(ServerContext& context, const std::string& data_dir,
                   const std::string& cache_dir, int levels);

}  // namespace fovea::server
