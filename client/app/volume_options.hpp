#pragma once
// The stream and picture options both volume front ends take (fovea-client and fovea-view),
// defined once so that their names, help, defaults and checks cannot drift apart: where to
// stream from (--server, --dataset, --fovea or --fovea-mm, --bandwidth) and how the 3-D picture
// is made (--view, --size, --tf, --renderer).

#include <CLI/CLI.hpp>
#include <string>

#include "common/util/errors.hpp"

namespace fovea::client {

/// The options as given; parsing their values is each consumer's (parse_world_view, ...).
struct VolumeArgs {
    std::string server, dataset, fovea, fovea_mm, bandwidth;
    std::string view = "+x";
    int size = 0;  ///< 0: one pixel per voxel column
    std::string tf = "mri-brain";
    std::string renderer = "thick";
};

/// Adds the nine options to `app`, bound to `a`.
inline void add_volume_options(CLI::App& app, VolumeArgs& a) {
    app.add_option("--server", a.server, "HOST:PORT of fovea-server");
    app.add_option("--dataset", a.dataset, "data set name (see fovea-client list)");
    app.add_option("--fovea", a.fovea, "fovea voxel i,j,k (default: the centre)");
    app.add_option("--fovea-mm", a.fovea_mm,
                   "fovea in world mm x,y,z (RAS; the nearest voxel under the data set's affine)");
    app.add_option("--bandwidth", a.bandwidth, "ask the server for at most this rate, e.g. 100M");
    app.add_option("--view", a.view,
                   "view in the world frame: left, right, anterior, posterior, superior, "
                   "inferior, +x, -x, +y, -y, +z, -z or az=DEG,el=DEG[,roll=DEG] (default +x)");
    app.add_option("--size", a.size,
                   "longer image side in pixels (default: one pixel per voxel column)");
    app.add_option("--tf", a.tf,
                   "transfer function: a preset (grayscale, mri-brain, ct-bone, ct-soft-tissue, "
                   "hot) or a ParaView JSON file (default mri-brain)");
    app.add_option("--renderer", a.renderer,
                   "thick (default: thick rays, adaptive exact rays off-axis), exact, leaves or "
                   "straightforward");
}

/// A stream needs a server and a data set, and takes at most one fovea (none: the centre).
/// Throws common::UsageError naming the options.
inline void check_volume_stream(const VolumeArgs& a) {
    if (a.server.empty() || a.dataset.empty()) {
        throw common::UsageError("streaming needs --server HOST:PORT and --dataset NAME");
    }
    if (!a.fovea.empty() && !a.fovea_mm.empty()) {
        throw common::UsageError(
            "give at most one of --fovea i,j,k or --fovea-mm x,y,z (default: the centre)");
    }
}

}  // namespace fovea::client
