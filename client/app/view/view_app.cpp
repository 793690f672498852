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
    add_volume_options(app, a);  // --server, --dataset, --fovea, --view, ... as fovea-client
    add_access_options(app, a.access);
    add_tf_range_options(app, a.tf_range);
    add_picture_options(app, a.picture);
    add_layout_option(app, a.layout, /*window=*/true);
    app.add_flag("--neurological", a.neurological,
                 "slices with the patient's right on the screen's right (default radiological: "
                 "on the left, as a film is read)");
    app.add_flag("--no-panel", a.no_panel, "no ImGui panel: the window is the picture");
    app.add_option("--script", a.script, "play timed input from FILE");
    if (const auto code = common::cli::parse(app, "fovea-view", argc, argv, out, err)) return *code;
    try {
        check_volume_stream(a);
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
