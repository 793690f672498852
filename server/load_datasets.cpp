#include "server/load_datasets.hpp"

#include <stdexcept>

#include "server/served_map.hpp"
#include "server/served_volume.hpp"

namespace fovea::server {

void load_datasets(ServerContext& context, const std::string& data_dir,
                   const std::string& cache_dir, int levels) {
    context.catalog = data_dir.empty() ? Catalog::phantoms() : Catalog::scan(data_dir);
    for (const auto& w : context.catalog.warnings()) context.log(w);
    TransformCache cache(cache_dir, context.log);
    for (const auto& entry : context.catalog.entries()) {
        try {
            if (entry.kind == proto::DatasetKind::map) {
                auto map = ServedMap::load(entry.name, entry.source, cache_dir, context.log);
                context.log("map " + entry.name + ": " +
                    std::to_string(map->topology().features.size()) + " features, " +
                    std::to_string(map->opened().total_tiles) + " tiles" +
                    (map->from_cache()
                         ? " (cached)"
                         : ", pyramid built in " +
                               std::to_string(map->build_seconds()).substr(0, 5) + " s"));
                context.maps[entry.name] = std::move(map);
            } else {
                context.volumes[entry.name] = cache.load(entry, levels);
            }
        } catch (const std::exception& e) {
            // One unreadable file does not stop the others from being served.
            context.log("skipping " + entry.name + ": " + e.what());
        }
    }
    if (context.volumes.empty() && context.maps.empty()) {
        throw std::runtime_error("no data set could be loaded");
    }
}

}  // namespace fovea::server
