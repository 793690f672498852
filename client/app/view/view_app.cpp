#include "client/app/view/view_app.hpp"

#include <CLI/CLI.hpp>
#include <ostream>
#include <string>

#include "client/app/view/map_view.hpp"
#include "client/app/view/volume_view.hpp"
#include "common/util/command_line.hpp"
#include "common/util/errors.hpp"

namespace fovea::client::view {

using namespace fovea::common;

int run_view(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
    if (argc > 1 && std::string(argv[1]) == "map")
        return detail::run_map_view(argc - 1, argv + 1, out, err);
    CLI::App app{
        "fovea-view: stream a volume from fovea-server into a window (`fovea-view map --help`: "
        "a map through the fisheye)"};
    detail::ViewArgs a;
    app.add_option("--server", a.server, "HOST:PORT of fovea-server")->required();
    add_access_options(app, a.access);
    app.add_option("--dataset", a.dataset, "data set name")->required();
    auto* fovea =
        app.add_option("--fovea", a.fovea, "first fovea voxel i,j,k (default: the centre)");
    app.add_option("--fovea-mm", a.fovea_mm,
                   "first fovea as a world position x,y,z in mm (RAS), converted to the nearest "
                   "voxel with the data set's affine once the stream is open")
        ->excludes(fovea);
    app.add_option("--view", a.view,
                   "view in the world frame: left, right, anterior, posterior, superior, "
                   "inferior, +x, -x, +y, -y, +z, -z or az=DEG,el=DEG[,roll=DEG] (default +x)");
    app.add_option("--size", a.size, "longer image side in pixels (default: one per column)");
    app.add_option("--tf", a.tf,
                   "transfer function: a preset (grayscale, mri-brain, ct-bone, ct-soft-tissue, "
                   "hot) or a ParaView JSON file (default mri-brain)");
    add_tf_range_options(app, a.tf_range);
    app.add_option("--renderer", a.renderer, "thick (default), straightforward or leaves");
    add_picture_options(app, a.picture);
    app.add_option("--bandwidth", a.bandwidth, "ask the server for at most this rate, e.g. 100M");
    add_layout_option(app, a.layout, /*window=*/true);
    app.add_flag("--neurological", a.neurological,
                 "slices with the patient's right on the screen's right (default radiological: "
                 "on the left, as a film is read)");
    app.add_flag("--no-panel", a.no_panel, "no ImGui panel: the window is the picture");
    app.add_option("--script", a.script, "play timed input from FILE");
    if (const auto code = common::cli::parse(app, "fovea-view", argc, argv, out, err)) return *code;
    try {
        return detail::stream_view(a, out, err);
    } catch (const UsageError& e) {
        err << "fovea-view: " << e.what() << "\n";
        return 2;
    } catch (const NetError& e) {
        err << "fovea-view: " << e.what() << "\n";
        return refused_as_usage(e) ? 2 : 1;
    } catch (const std::exception& e) {
        err << "fovea-view: " << e.what() << "\n";
        return 1;
    }
}

}  // namespace fovea::client::view
