#pragma once
// The map flags both map front ends share (`fovea-client map`, `fovea-view map`): one
// definition, with the same ranges, so a value the one refuses the other refuses too.

#include <CLI/CLI.hpp>
#include <string>

namespace fovea::client {

/// The fisheye, the smoothing and the feature filter, as both map commands take them.
struct MapViewArgs {
    double distortion = 3;
    double gamma = 0.01;
    double extent_km = 150;
    std::string layers, where;
};

inline void add_map_options(CLI::App& app, MapViewArgs& args) {
    app.add_option("--d", args.distortion, "fisheye distortion factor (default 3)")
        ->check(CLI::Range(0.0, 100.0));
    app.add_option("--gamma", args.gamma, "largest relative area change of a region (default 0.01)")
        ->check(CLI::Range(1e-9, 0.5));
    app.add_option("--layers", args.layers, "layers to keep, comma-separated");
    app.add_option("--where", args.where,
                   "features to keep: KEY=V, KEY^=PREFIX or KEY!=V, comma-separated");
    app.add_option("--extent-km", args.extent_km,
                   "ground radius shown in the fisheye's circle (default 150)")
        ->check(CLI::Range(0.001, 20000.0));
}

}  // namespace fovea::client
