#pragma once
// `fovea-client map`: stream a map in foveal order and draw it through the fisheye, before and
// after the topology-preserving smoothing (issue 5).

#include <filesystem>
#include <iosfwd>
#include <string>

#include "client/map/line_smoothing.hpp"
#include "client/map/map_view.hpp"
#include "client/net/connection.hpp"

namespace fovea::client {

struct MapCommandOptions {
    std::string server;  ///< HOST:PORT
    Access access;       ///< TLS and token
    std::string dataset;
    double lon = 0, lat = 0;
    double distortion = 3;
    double extent_km = 150;
    int size_px = 512;
    std::string layers, where;
    /// `--fill PROPERTY`: regions filled by the property's value (`id`, `layer` or a feature
    /// property; `region` for one colour per region); empty: unfilled.
    std::string fill;
    /// `--names PROPERTY`: the property's value written inside each region that has room.
    std::string names;
    /// `--annotate`: the fovea marked and the fisheye's scale legend.
    bool annotate = false;
    map::SmoothingParams smoothing;
    std::filesystem::path out_dir = "out";
};

/// Runs the map pipeline; writes before/after PNG, SVG and GeoJSON and map.json into out_dir.
/// Returns 0, or throws (NetError, common::FormatError, common::UsageError).
int run_map_command(const MapCommandOptions& options, std::ostream& out);

/// The map pipeline on a MapData already at hand (the stream's or a file's): filter,
/// fisheye, smoothing, outputs. Returns map.json's content.
std::string draw_map(const common::geo::MapData& data, const MapCommandOptions& options,
                     double stream_ms_first, double stream_ms_done, std::size_t tiles);

}  // namespace fovea::client
