#pragma once
// Internals the volume view and the map view of fovea-view share: the clock, the UI's pace,
// the no-display message and the line log. Not part of the app's interface (see view_app.hpp).

#include <chrono>
#include <mutex>
#include <ostream>
#include <string>

namespace fovea::client::view::detail {

using Clock = std::chrono::steady_clock;

/// What fovea-view says when no window can be opened.
inline constexpr const char* no_display_message =
    "fovea-view: no display (DISPLAY is not set or cannot be opened); use fovea-client for "
    "headless rendering, or run under xvfb-run";
/// The UI thread's frame period.
inline constexpr auto ui_period = std::chrono::microseconds(16667);  // about 60 Hz

/// Lines from several threads, each whole and flushed at once (a test reads them as they come).
class Log {
  public:
    explicit Log(std::ostream& out) : m_out(out) {}
    void line(const std::string& text) {
        std::lock_guard lock(m_mutex);
        m_out << text << "\n" << std::flush;
    }

  private:
    std::mutex m_mutex;
    std::ostream& m_out;
};

}  // namespace fovea::client::view::detail
