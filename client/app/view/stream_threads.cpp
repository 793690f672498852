#include "client/app/view/stream_threads.hpp"

#include <chrono>
#include <cmath>
#include <exception>
#include <string>
#include <utility>
#include <variant>

#include "client/app/composition.hpp"
#include "client/app/view/picking.hpp"
#include "common/util/errors.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;
using namespace std::chrono_literals;

void receive_loop(Connection& connection, Shared& sh, Clock::time_point t0) {
    std::vector<std::uint8_t> raw;
    try {
        while (true) {
            std::deque<proto::Message> sends;
            {
                std::lock_guard lock(sh.mutex);
                if (sh.quit) break;
                sends.swap(sh.to_send);
                // Queued as arrivals at once, so a screenshot's count never misses one in between.
                for (const auto& m : sends) {
                    sh.arrivals.push_back({micros_since(t0), true, m, 0});
                    if (const auto* f = std::get_if<proto::SetFovea>(&m)) {
                        const auto& v = f->fovea.value;
                        sh.sent_fovea =
                            Position3{std::int64_t(v[0]), std::int64_t(v[1]), std::int64_t(v[2])};
                    }
                }
                sh.arrived += sends.size();
            }
            if (!sends.empty()) sh.cv.notify_all();
            for (const auto& m : sends) connection.send(m);
            proto::Message message;
            try {
                message = connection.receive(50ms, &raw);
            } catch (const NetError& e) {
                if (e.timed_out()) continue;
                throw;
            }
            const auto* error = std::get_if<proto::Error>(&message);
            const std::string failure =
                error ? "the server ended the stream: " + error->sentence : "";
            {
                std::lock_guard lock(sh.mutex);
                sh.arrivals.push_back({micros_since(t0), false, std::move(message), raw.size()});
                ++sh.arrived;
                if (error) {
                    sh.ended = true;
                    sh.failure = failure;
                }
            }
            sh.cv.notify_all();
            if (error) return;
        }
        connection.send(proto::Close{});
        connection.close();
    } catch (const std::exception& e) {
        std::lock_guard lock(sh.mutex);
        sh.ended = true;
        sh.failure = e.what();
    }
    sh.cv.notify_all();
}

namespace {

// Feeds what arrived to the player in order, noting the moves the UI made (the click-to-
// refined-picture figure). Throws what the player throws: the stream is then unusable.
void feed_all(Player& player, const std::deque<Arrival>& due, Log& log,
              const std::optional<Clock::time_point>& click_time, bool& moved, bool& refined_data) {
    for (const auto& a : due) {
        player.feed(a);
        if (!a.sent && moved && std::holds_alternative<proto::NodeBatch>(a.message)) {
            refined_data = true;
        }
        if (a.sent) {
            if (const auto* s = std::get_if<proto::SetFovea>(&a.message)) {
                moved = click_time.has_value();
                const auto& v = s->fovea.value;
                log.line("fovea " + std::to_string(std::int64_t(v[0])) + "," +
                         std::to_string(std::int64_t(v[1])) + "," +
                         std::to_string(std::int64_t(v[2])));
            }
        }
    }
}

}  // namespace

void render_loop(Shared& sh, Log& log, std::ostream& err, Settings initial) {
    PlayerOptions options;
    options.out_dir = ".";  // the Player writes nothing here: only render_now is used
    options.write_frames = false;
    options.render = initial.render;
    options.renderer = initial.renderer;
    options.tf = initial.tf;
    options.tf_range = initial.tf_range;
    options.tf_default = initial.tf_default;
    options.slice_convention = initial.convention;
    Player player(options);
    Layout layout = initial.layout;
    int canvas_side = initial.canvas_side;
    RenderSettings wanted_render = initial.render;
    std::optional<Position3> drawn_fovea;  // the slices' fovea in the last picture
    std::uint64_t fed = 0;                 // arrivals applied
    std::uint64_t applied_generation = 0;
    // Click-to-refined-picture figure: from the click to the first frame showing nodes that
    // arrived after the SetFovea went out.
    std::optional<Clock::time_point> click_time;
    bool moved = false, refined_data = false;
    while (true) {
        std::deque<Arrival> due;
        Settings settings;
        std::uint64_t generation = 0;
        std::optional<std::pair<int, int>> pick;
        RenderSettings pick_render;
        {
            std::unique_lock lock(sh.mutex);
            sh.cv.wait(lock, [&] {
                return sh.quit || !sh.arrivals.empty() || sh.pick ||
                       sh.desired_generation != applied_generation;
            });
            if (sh.quit) return;
            due.swap(sh.arrivals);
            settings = sh.desired;
            generation = sh.desired_generation;
            pick = std::exchange(sh.pick, std::nullopt);
            sh.picking = pick.has_value();
            pick_render = sh.pick_render;
            sh.busy = true;
        }
        std::string error;
        try {
            feed_all(player, due, log, click_time, moved, refined_data);
            fed += due.size();
            // At once, not after the render: the UI steps slices from where the fovea is.
            const auto& g = player.fovea();
            std::lock_guard lock(sh.mutex);
            sh.figures.fovea =
                Position3{std::int64_t(std::floor(g[0])), std::int64_t(std::floor(g[1])),
                          std::int64_t(std::floor(g[2]))};
        } catch (const std::exception& e) {
            {
                std::lock_guard lock(sh.mutex);
                sh.broken = sh.ended = sh.quit = true;
                sh.failure = std::string("the stream cannot be applied: ") + e.what();
            }
            sh.cv.notify_all();
            return;
        }
        try {
            bool redraw = false;
            if (generation != applied_generation) {
                PlayerOptions& o = player.options();
                redraw = true;
                o.render = settings.render;
                o.renderer = settings.renderer;
                wanted_render = settings.render;
                layout = settings.layout;
                canvas_side = settings.canvas_side;
                if (settings.tf != o.tf) player.set_tf(settings.tf);
                applied_generation = generation;
            }
            std::optional<Position3> picked;
            if (pick && player.is_open() && player.baked_tf()) {
                picked = pick_voxel(player.store(), *player.baked_tf(), pick_render, player.fovea(),
                                    pick->first, pick->second);
                if (!picked) err << "fovea-view: nothing visible under the click\n";
                if (picked) {
                    click_time = Clock::now();
                    moved = refined_data = false;
                }
            }
            std::shared_ptr<ComposedFrame> frame;
            const auto& g = player.fovea();
            const Position3 fovea_voxel{std::int64_t(std::floor(g[0])),
                                        std::int64_t(std::floor(g[1])),
                                        std::int64_t(std::floor(g[2]))};
            const bool slices_moved = layout != Layout::volume && drawn_fovea != fovea_voxel;
            if (player.is_open() && (player.changed() || redraw || slices_moved)) {
                frame = compose(player, layout, canvas_side, wanted_render);
                drawn_fovea = fovea_voxel;
                if (click_time && refined_data) {
                    log.line("refined picture " +
                             std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(
                                                Clock::now() - *click_time)
                                                .count()) +
                             " ms after the click");
                    click_time.reset();
                    moved = refined_data = false;
                }
            }
            std::lock_guard lock(sh.mutex);
            if (picked) sh.to_send.push_back(proto::SetFovea{voxel_spec(*picked)});
            sh.picking = false;
            if (frame) {
                sh.frame = std::move(frame);
                ++sh.frame_serial;
            }
            const CoefficientStore& store = player.store();
            sh.figures.bytes = player.wire_bytes();
            sh.figures.nodes = store.is_open() ? store.node_count() : 0;
            sh.figures.total_nodes = store.is_open() ? store.opened().total_nodes : 0;
            sh.figures.rate = store.complete_rate();
            sh.figures.done = player.done();
            if (store.is_open()) sh.figures.tf_range = tf_range_text(player);
            sh.figures.fovea = fovea_voxel;
        } catch (const std::exception& e) {
            error = e.what();
        }
        {
            std::lock_guard lock(sh.mutex);
            sh.rendered_generation = applied_generation;
            sh.applied = fed;
            sh.picking = false;
            sh.busy = false;
            if (!error.empty()) {
                sh.render_error = error;
                // A settings change that failed (a bad TF file) must not leave the UI waiting.
                sh.rendered_generation = sh.desired_generation = applied_generation = generation;
            }
        }
        sh.cv.notify_all();
        if (!error.empty()) err << "fovea-view: " << error << "\n";
    }
}

}  // namespace fovea::client::view::detail
