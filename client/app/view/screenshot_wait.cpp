#include "client/app/view/screenshot_wait.hpp"

#include <utility>

namespace fovea::client::view::detail {

void ScreenshotWait::ask(std::string file, Clock::time_point now) {
    m_shot = Shot{std::move(file), std::nullopt, 0, now, 0};
}

ScreenshotWait::Poll ScreenshotWait::poll(const ShotProgress& s, Clock::time_point now) {
    Poll result;
    if (!m_shot) return result;
    if (!m_shot->target && !s.click_waiting && !s.click_picking && !s.sends_waiting) {
        m_shot->target = s.arrived;
        m_shot->generation = s.desired_generation;
    }
    const bool ready = s.quit || (s.ended && s.applied >= s.arrived) ||
                       (m_shot->target && s.applied >= *m_shot->target &&
                        s.rendered_generation >= m_shot->generation && !s.click_waiting);
    if (ready && m_shot->target)
        result.log = "screenshot " + m_shot->file + " after " + std::to_string(m_shot->ui_frames) +
                     " UI frames, showing " + std::to_string(*m_shot->target) + " messages";
    if (!ready && now - m_shot->asked < screenshot_patience) {
        ++m_shot->ui_frames;
        return result;
    }
    result.write = std::exchange(m_shot, std::nullopt)->file;
    return result;
}

}  // namespace fovea::client::view::detail
