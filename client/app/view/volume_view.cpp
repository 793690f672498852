// stream_view, the volume view's entry: the options checked before anything connects, the
// window, the stream opened (Hello, the data set's facts, Open, Opened), then the three
// threads — the receiver and the render thread (stream_threads.hpp) and the UI (App,
// volume_app.hpp) — meeting in Shared (shared.hpp) until the window quits.

#include "client/app/view/volume_view.hpp"

#include <memory>
#include <optional>
#include <ostream>
#include <thread>

#include "client/app/view/script.hpp"
#include "client/app/view/shared.hpp"
#include "client/app/view/stream_threads.hpp"
#include "client/app/view/view_common.hpp"
#include "client/app/view/volume_app.hpp"
#include "client/app/view/window.hpp"
#include "client/net/connection.hpp"
#include "client/render/world_view.hpp"
#include "common/foveal/fovea.hpp"
#include "common/util/bandwidth.hpp"
#include "common/util/errors.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;
using namespace std::chrono_literals;

namespace {

// Hello, the data set's facts (for the default fovea), Open, Opened: done before the threads
// start, so an unknown data set is one clear error. With --fovea-mm the stream opens at the
// centre voxel and `moved_to` is the voxel the world position falls in, known once Opened
// gives the affine (the caller sends it as a SetFovea).
proto::Opened open_stream(Connection& c, const ViewArgs& args, const std::string& token,
                          std::uint64_t bandwidth_bps, Position3& fovea_out,
                          std::optional<Position3>& moved_to) {
    say_hello(c, "fovea-view", token);
    Position3 fovea{};
    if (args.fovea.empty()) {
        c.send(proto::ListDatasets{});
        // As fovea-client opens; a name the catalog lacks still goes to Open, whose refusal
        // names the closest names.
        fovea = centre_voxel(expect_message<proto::DatasetList>(c, 10s), args.dataset)
                    .value_or(Position3{0, 0, 0});
    } else {
        fovea = parse_voxel(args.fovea, "--fovea");
    }
    proto::Open open;
    open.dataset = args.dataset;
    open.fovea = voxel_spec(fovea);
    open.bandwidth_bps = bandwidth_bps;
    c.send(open);
    const proto::Opened opened = expect_message<proto::Opened>(c, 30s);
    fovea_out = fovea;
    if (!args.fovea_mm.empty()) {
        moved_to = voxel_from_world(parse_vec3(args.fovea_mm, "--fovea-mm"), Affine{opened.affine},
                                    opened.dims, "--fovea-mm");
    }
    return opened;
}

}  // namespace

int stream_view(const ViewArgs& args, std::ostream& out, std::ostream& err) {
    Settings settings;
    settings.render.view = parse_world_view(args.view);
    settings.render.size = args.size;
    args.picture.apply(settings.render);
    settings.renderer = parse_renderer(args.renderer);
    settings.reference_kept = settings.renderer == RendererKind::straightforward;
    settings.tf = args.tf_range.tf_spec(args.tf);  // --labels
    settings.layout = parse_layout_option(args.layout);
    settings.convention =
        args.neurological ? SliceConvention::neurological : SliceConvention::radiological;
    if (args.size > 0) settings.canvas_side = args.size;
    if (settings.layout != Layout::volume && args.size > 0 && args.size < 16)
        throw UsageError("--layout " + args.layout +
                         " needs --size 16 or more (its panes share it)");
    if (args.size < 0 || args.size > 16384)
        throw UsageError("--size must be 0..16384 (0: one pixel per smallest voxel spacing)");
    const std::uint64_t bps = args.bandwidth.empty() ? 0 : parse_bandwidth_bps(args.bandwidth);
    if (!args.script.empty()) read_script(args.script);  // a bad script fails before connecting
    if (!args.fovea.empty() && !args.fovea_mm.empty())
        throw UsageError("--fovea and --fovea-mm: give one of them");
    if (!args.fovea_mm.empty()) parse_vec3(args.fovea_mm, "--fovea-mm");  // fails early too
    check_transfer_function_spec(settings.tf);  // a preset name, or a ParaView file that loads
    settings.tf_range = args.tf_range.resolve();
    settings.tf_default = args.tf_range.default_range();
    const Access access = args.access.resolve();

    // The display first: without one there is nothing to do, whatever the server says.
    std::unique_ptr<Window> window;
    try {
        window = std::make_unique<Window>(
            args.size > 0 ? args.size : 256, args.size > 0 ? args.size : 256,
            args.no_panel ? 0 : panel_width_px, "fovea-view " + args.dataset);
    } catch (const NoDisplay&) {
        err << no_display_message << "\n";
        return 1;
    }

    const auto t0 = Clock::now();
    const auto [host, port] = parse_host_port(args.server);
    auto connection = Connection::connect(host, port, 5s, access.tls);
    Position3 fovea{};
    std::optional<Position3> moved_to;
    const proto::Opened opened = open_stream(*connection, args, access.token, bps, fovea, moved_to);

    Log log(out);
    Shared sh;
    sh.desired = settings;
    // The player learns the stream and the fovea as fovea-client's does: Open sent, Opened.
    proto::Open open;
    open.dataset = args.dataset;
    open.fovea = voxel_spec(fovea);
    sh.arrivals.push_back({0, true, open, 0});
    sh.arrivals.push_back({micros_since(t0), false, opened, 0});
    sh.arrived = 2;
    log.line("fovea " + std::to_string(fovea[0]) + "," + std::to_string(fovea[1]) + "," +
             std::to_string(fovea[2]));
    if (moved_to) {
        // The receiver sends it first; the render thread logs it as `fovea i,j,k` then.
        const Position3& v = *moved_to;
        log.line("fovea-mm " + args.fovea_mm + " is voxel " + std::to_string(v[0]) + "," +
                 std::to_string(v[1]) + "," + std::to_string(v[2]));
        sh.to_send.push_back(proto::SetFovea{voxel_spec(v)});
    }
    log.line("view " + view_text(settings.render.view));

    std::thread receiver(receive_loop, std::ref(*connection), std::ref(sh), t0);
    std::thread renderer(render_loop, std::ref(sh), std::ref(log), std::ref(err), settings);
    {
        App app(args, *window, sh, log, err, t0, opened);
        app.run();
    }
    {
        std::lock_guard lock(sh.mutex);
        sh.quit = true;
    }
    sh.cv.notify_all();
    renderer.join();
    receiver.join();
    std::lock_guard lock(sh.mutex);
    if (!sh.failure.empty()) err << "fovea-view: " << sh.failure << "\n";
    return sh.broken ? 1 : 0;
}

}  // namespace fovea::client::view::detail
