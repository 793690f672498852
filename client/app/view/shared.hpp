#pragma once
// What the volume view's three threads share (the receiver, the render thread, the UI): the
// settings the UI asks for, the live figures the panel shows, and `Shared`, the one struct they
// meet in, every field under its mutex. The data flows one way through it: the receiver queues
// arrivals, the render thread turns them into Frames, the UI shows the newest; the UI's wishes
// (settings, a click, a message to send) go back the same way.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>


#include "client/app/opening_fovea.hpp"
#include "client/app/player.hpp"
#include "client/app/composition.hpp"
#include "client/app/layout.hpp"
#include "client/app/view/view_common.hpp"
#include "client/render/slices.hpp"
#include "client/render/view.hpp"
#include "proto/wire.hpp"

namespace fovea::client::view::detail {

/// What a render depends on besides the data: changed by the UI, applied by the render thread.
struct Settings {
    RenderSettings render;
    RendererKind renderer = RendererKind::thick;
    bool reference_kept = false;  ///< the node set is kept: R can reach straightforward
    std::string tf = "mri-brain";
    std::optional<TfRange> tf_range;  ///< --window/--level or --tf-range; none: tf_default
    TfDefaultRange tf_default = TfDefaultRange::automatic;
    Layout layout = Layout::volume;
    int canvas_side = 512;  ///< the square the panes share (every layout but the 3-D one)
    SliceConvention convention = SliceConvention::radiological;
};

/// Live figures for the panel.
struct Figures {
    std::uint64_t bytes = 0;
    std::size_t nodes = 0;
    std::uint64_t total_nodes = 0;
    std::uint32_t rate = 0;
    bool done = false;
    std::optional<common::Position3> fovea;
    std::string tf_range;  ///< "LO..HI (where from)", once open
};

/// What the three threads share; every field under `mutex`.
struct Shared {
    std::mutex mutex;
    std::condition_variable cv;
    // receiver → render thread
    std::deque<Arrival> arrivals;
    bool ended = false;
    std::string failure;  ///< why the stream ended ("" for a normal close)
    // UI / render thread → receiver (which owns the socket)
    std::deque<proto::Message> to_send;
    /// The voxel of the newest SetFovea that left to_send: where the fovea is going, known
    /// before the render thread applies it.
    std::optional<common::Position3> sent_fovea;
    // UI → render thread
    Settings desired;
    std::uint64_t desired_generation = 0;
    std::optional<std::pair<int, int>> pick;  ///< image pixel of a click
    bool picking = false;                     ///< the render thread holds a pick not yet sent
    RenderSettings pick_render;               ///< the view of the picture clicked
    bool quit = false;
    /// The data could not be applied (a malformed message from the server): nothing after it
    /// can be trusted, so the stream stops, the window closes and fovea-view exits non-zero.
    bool broken = false;
    // render thread → UI
    std::shared_ptr<const ComposedFrame> frame;
    std::uint64_t frame_serial = 0;
    std::uint64_t rendered_generation = 0;
    bool busy = false;
    Figures figures;
    std::string render_error;
    /// Messages queued as arrivals so far, and how many of them the render thread has applied
    /// in rounds that have finished (their picture, if they changed it, published): a
    /// screenshot waits for what had arrived when it was asked for (screenshot_wait.hpp).
    std::uint64_t arrived = 0;
    std::uint64_t applied = 0;
};

/// Microseconds from `t0` to now (the arrivals' and the panel's clock).
inline std::uint64_t micros_since(Clock::time_point t0) {
    return static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0).count());
}

}  // namespace fovea::client::view::detail
