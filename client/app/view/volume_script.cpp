// The App's --script player (script.hpp's language): each action at its time, fed to the
// same input handling as the window's events; a drag one mouse move a UI frame; a screenshot
// or a `wait done` holds the next action back without holding up the window.

#include <algorithm>
#include <chrono>
#include <cmath>

#include "client/app/view/volume_app.hpp"

namespace fovea::client::view::detail {

InputEvent App::mouse(InputEvent::Kind kind, double x, double y, bool shift) const {
    InputEvent e;
    e.kind = kind;
    e.x = x;
    e.y = y;
    e.shift = shift;
    return e;
}

// Plays the scripted drag on: one move a frame, the release (and, within the slop, the
// click) at the end. False while it still runs.
bool App::play_drag() {
    if (!m_script_drag.active) return true;
    const Action& a = m_script_drag.act;
    const double elapsed_ms =
        std::chrono::duration<double, std::milli>(Clock::now() - m_script_drag.start).count();
    const double f = a.ms > 0 ? std::min(1.0, elapsed_ms / a.ms) : 1.0;
    const double x = a.a + f * (a.c - a.a), y = a.b + f * (a.d - a.b);
    handle(mouse(InputEvent::Kind::move, x, y, a.shift), true);
    if (f < 1) return false;
    handle(mouse(InputEvent::Kind::release, x, y, a.shift), true);
    if (std::hypot(a.c - a.a, a.d - a.b) < click_slop_px)
        handle(mouse(InputEvent::Kind::click, a.a, a.b), true);
    m_script_drag.active = false;
    return true;
}

void App::run_script() {
    if (m_shot.waiting()) return;  // the screenshot asked for comes first
    if (m_waiting_done) {
        if (!stream_done() && Clock::now() < *m_waiting_done) return;
        m_waiting_done.reset();
    }
    if (!play_drag()) return;
    while (m_next_action < m_script.size() && Clock::now() >= m_resume) {
        const Action& act = m_script[m_next_action++];
        switch (act.kind) {
            case Action::Kind::wait:
                log_action(act.text);
                m_resume = Clock::now() + std::chrono::microseconds(std::llround(act.a * 1e3));
                break;
            case Action::Kind::wait_done:
                log_action(act.text);
                m_waiting_done =
                    Clock::now() + std::chrono::microseconds(std::llround(act.a * 1e3));
                if (!stream_done()) return;
                m_waiting_done.reset();
                break;
            case Action::Kind::click:
                log_action(act.text);
                handle(mouse(InputEvent::Kind::click, act.a, act.b), true);
                break;
            case Action::Kind::drag:
                log_action(act.text);
                handle(mouse(InputEvent::Kind::press, act.a, act.b, act.shift), true);
                m_script_drag = {true, act, Clock::now()};
                if (!play_drag()) return;
                break;
            case Action::Kind::wheel: {
                log_action(act.text);
                InputEvent e = mouse(InputEvent::Kind::scroll, 0.5 * m_window.image_width(),
                                     0.5 * m_window.image_height());
                e.wheel = act.a;
                handle(e, true);
                break;
            }
            case Action::Kind::key:
                log_action(act.text);
                handle({InputEvent::Kind::key, act.key, 0, 0}, true);
                break;
            case Action::Kind::screenshot:
                log_action("screenshot " + act.text);
                screenshot(act.text);
                if (m_shot.waiting()) return;
                break;
            case Action::Kind::quit:
                log_action(act.text);
                m_quit = true;
                return;
        }
    }
}

}  // namespace fovea::client::view::detail
