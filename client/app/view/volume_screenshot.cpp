// The App's screenshots: asked for by S or a script, written once ScreenshotWait says the
// picture holds what had arrived when they were asked for — the picture itself without the
// panel, the window read back with it.

#include <chrono>

#include "client/app/view/volume_app.hpp"
#include "client/io/image_io.hpp"
#include "common/util/errors.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;

// Asks for a screenshot: it is written once the picture shows everything that had arrived
// by then, with the settings asked for — the window keeps running meanwhile, and a script
// waits for it before its next action.
void App::screenshot(const std::string& file) {
    m_shot.ask(file, Clock::now());
    take_screenshot_when_ready();
}

// Writes the pending screenshot if its picture is ready (screenshot_wait.hpp).
void App::take_screenshot_when_ready() {
    if (!m_shot.waiting()) return;
    ScreenshotWait::Poll poll;
    {
        std::lock_guard lock(m_sh.mutex);
        ShotProgress progress;
        progress.arrived = m_sh.arrived;
        progress.applied = m_sh.applied;
        progress.desired_generation = m_sh.desired_generation;
        progress.rendered_generation = m_sh.rendered_generation;
        progress.click_waiting = m_sh.pick.has_value();
        progress.click_picking = m_sh.picking;
        progress.sends_waiting = !m_sh.to_send.empty();
        progress.quit = m_sh.quit;
        progress.ended = m_sh.ended;
        poll = m_shot.poll(progress, Clock::now());
        if (poll.log) m_log.line(*poll.log);
    }
    if (!poll.write) return;
    pull_frame();
    write_screenshot(*poll.write);
}

// Writes what the window shows: with no panel that is the picture itself (no overlays);
// with one, the window read back.
void App::write_screenshot(const std::string& file) {
    try {
        if (m_args.no_panel) {
            if (!m_frame) throw FormatError("no picture yet");
            if (m_frame->layout == Layout::volume) {
                write_image(m_frame->image, file);  // the exact floats
            } else {
                const Canvas& c = m_frame->canvas;
                write_image(from_rgb8(c.width, c.height, c.rgb), file);
            }
        } else {
            Capture capture;
            draw(&capture);
            write_image(from_rgb8(capture.width, capture.height, capture.rgb), file);
        }
    } catch (const std::exception& e) {
        m_err << "fovea-view: screenshot " << file << ": " << e.what() << "\n";
    }
}

}  // namespace fovea::client::view::detail
