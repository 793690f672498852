#pragma once
// The volume view's screenshot wait: a screenshot is written only once the picture shows
// everything that had arrived when it was asked for, with the settings asked for by then — not
// at a quiet moment, which a slow link never gives, and without holding up the window. A click
// or a message still to be sent when it is asked joins what it waits for (the picture after
// the click). It is taken as it is after `screenshot_patience`, or once the stream ended and
// all of it is applied. Pure bookkeeping over counters the caller reads from Shared: no
// window, no thread; the caller passes the time.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "client/app/view/view_common.hpp"

namespace fovea::client::view::detail {

/// How long a screenshot waits for its picture before it is taken as it is.
inline constexpr auto screenshot_patience = std::chrono::seconds(60);

/// The stream's progress as a screenshot sees it, read under Shared's mutex.
struct ShotProgress {
    std::uint64_t arrived = 0;  ///< messages queued as arrivals so far (Shared::arrived)
    std::uint64_t applied = 0;  ///< of them, applied in finished render rounds (Shared::applied)
    std::uint64_t desired_generation = 0;   ///< the settings asked for
    std::uint64_t rendered_generation = 0;  ///< the settings the last finished round applied
    bool click_waiting = false;  ///< a click the render thread has not taken (Shared::pick)
    bool click_picking = false;  ///< one it holds, its SetFovea not yet queued
    bool sends_waiting = false;  ///< messages not yet sent (Shared::to_send non-empty)
    bool quit = false, ended = false;
};

/// At most one screenshot waiting (a new one replaces it). Thread safety: none (the UI's).
class ScreenshotWait {
  public:
    /// What poll says about the waiting screenshot.
    struct Poll {
        /// The file to write now (its picture is ready, or it waited long enough); the
        /// screenshot is then no longer waiting.
        std::optional<std::string> write;
        /// A line for the log when it is ready with its target fixed.
        std::optional<std::string> log;
    };

    /// Asks for a screenshot into `file` at time `now`.
    void ask(std::string file, Clock::time_point now);
    bool waiting() const { return m_shot.has_value(); }
    /// Once a UI frame (and at once after ask): fixes what the screenshot waits for when no
    /// click or send is in flight, and says whether to write it now. Every frame it waits is
    /// counted (the log line names them).
    Poll poll(const ShotProgress& progress, Clock::time_point now);
    /// The message count the waiting screenshot waits for, once fixed.
    std::optional<std::uint64_t> target() const { return m_shot ? m_shot->target : std::nullopt; }

  private:
    struct Shot {
        std::string file;
        std::optional<std::uint64_t> target;
        std::uint64_t generation = 0;
        Clock::time_point asked;
        std::uint64_t ui_frames = 0;  // drawn while it waited
    };
    std::optional<Shot> m_shot;
};

}  // namespace fovea::client::view::detail
