#pragma once
// The volume view's two worker threads. The receiver owns the socket: it queues what arrives
// and sends what the UI and the render thread queued, between 50 ms receives. The render
// thread owns the Player: it feeds what arrived, applies the settings and clicks the UI asked
// for, composes a ComposedFrame when the picture changed and publishes it. They meet the UI only in
// Shared (shared.hpp).

#include <ostream>

#include "client/app/view/shared.hpp"
#include "client/app/view/view_common.hpp"
#include "client/net/connection.hpp"

namespace fovea::client::view::detail {

/// Receives frames until the connection breaks or the UI quits, sending queued messages
/// between 50 ms receives. Unlike fovea-client it stays after Done: a click may move the fovea
/// and the server then streams on. `t0`: the connection's start, the arrivals' clock.
void receive_loop(Connection& connection, Shared& sh, Clock::time_point t0);

/// The render thread, until Shared::quit or a stream it cannot apply (Shared::broken). Logs
/// each SetFovea applied (`fovea i,j,k`) and the click-to-refined-picture time; render errors
/// go to `err`.
void render_loop(Shared& sh, Log& log, std::ostream& err, Settings initial);

}  // namespace fovea::client::view::detail
