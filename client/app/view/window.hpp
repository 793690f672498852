#pragma once
// Window: the one place fovea-view touches GLFW and OpenGL. A GLFW window with a legacy
// OpenGL 2.1 context (what Mesa's llvmpipe runs under Xvfb: no GPU needed) that shows a CPU
// framebuffer through one texture on one quad, with an optional Dear ImGui panel to its
// right. Input arrives as InputEvents, so a script and the keyboard drive the app alike. The
// picture sits centred in the image area, scaled down (never up) when larger; placement() says
// where. Dear ImGui runs with or without the panel, so a view may draw overlays over the
// picture (overlay_draw_list) between begin_frame and end_frame.
//
// Thread safety: none; every call from the thread that opened the window (GLFW requires the
// main thread).

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "client/render/image.hpp"

struct ImDrawList;  // Dear ImGui's

namespace fovea::client::view {

/// No window can be opened: no X display, or no GL context on it.
class NoDisplay : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// The keys fovea-view acts on (issue 6), whatever produced them.
enum class Key {
    view1,
    view2,
    view3,
    view4,
    view5,
    view6,
    reset_view,
    crosshair,
    layout,
    tf,
    emphasis,
    filter,
    renderer,
    plus,
    minus,
    bandwidth,
    screenshot,
    help,
    escape,
};

/// Parses a script key name (0..6, C, L, T, E, F, R, S, H, ESC, PLUS, MINUS, B; case-insensitive);
/// nullopt for anything else.
std::optional<Key> parse_key(const std::string& name);
/// The script name of a key ("1", "T", "ESC", …).
std::string to_string(Key key);

/// A left press and release closer than this (window pixels) is a click, not a drag.
inline constexpr double click_slop_px = 4;

/// One input, at window pixel (x, y) (row 0 at the top) where it has one:
///   key      a key press
///   press    a mouse button went down over the image area (`button`: 0 left, 1 right;
///            `shift`: Shift was held)
///   move     the cursor moved (reported while a button is held, also outside the image)
///   release  the held button came up
///   click    after a release: the left button went down and up within click_slop_px
///   scroll   the wheel turned over the image area by `wheel` notches (> 0: away from the user)
///   resize   the user resized the window: the image area is now x × y pixels
struct InputEvent {
    enum class Kind { key, click, press, move, release, scroll, resize } kind = Kind::key;
    Key key = Key::escape;
    double x = 0, y = 0;
    int button = 0;
    bool shift = false;
    double wheel = 0;
};

/// Where the picture lies in the window: its top-left corner and window pixels per picture
/// pixel.
struct Placement {
    double x = 0, y = 0, scale = 1;
    int width = 0, height = 0;  ///< the picture's size in its own pixels (0: none yet)
    /// Picture pixel-space point (x, y) of window point (wx, wy), and back.
    std::pair<double, double> to_picture(double wx, double wy) const {
        return {(wx - x) / scale, (wy - y) / scale};
    }
    std::pair<double, double> to_window(double px, double py) const {
        return {x + px * scale, y + py * scale};
    }
};

/// An 8-bit RGB picture of the window, row 0 at the top.
struct Capture {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;
};

class Window {
  public:
    /// Opens a window of `width` × `height` pixels (the image area; `panel_width` more to its
    /// right when > 0, where the ImGui panel lives). Throws NoDisplay when GLFW cannot start or
    /// no window or context can be made.
    Window(int width, int height, int panel_width, const std::string& title);
    ~Window();
    Window(const Window&) = delete;
    Window& operator=(const Window&) = delete;

    /// Resizes the image area (the window follows; the panel keeps its width). The user may
    /// resize the window too: the image area then takes all of it beside the panel, and a
    /// resize event reports it.
    void set_image_size(int width, int height);
    int image_width() const;
    int image_height() const;
    /// True once the user closed the window.
    bool should_close() const;

    /// Handles pending window-system events; the input they carried is in take_events().
    void poll();
    /// The input gathered since the last call, oldest first. Clicks on the panel are left to
    /// ImGui and not reported.
    std::vector<InputEvent> take_events();

    /// Replaces the picture shown (8-bit RGB, row 0 at the top, any size: it is drawn centred
    /// in the image area, scaled down to fit).
    void set_picture(int width, int height, const std::vector<std::uint8_t>& rgb);
    /// Where the current picture is drawn.
    Placement placement() const;
    /// Starts a frame: after this the caller may build ImGui widgets (the panel, when there is
    /// one) and draw overlays.
    void begin_frame();
    /// The ImGui draw list drawn over the picture (below the panel); valid between begin_frame
    /// and end_frame. Its coordinates are window pixels.
    ImDrawList* overlay_draw_list();
    /// Draws the picture and the panel and shows them; `capture`, when given, receives exactly
    /// what was drawn (read back before the swap).
    void end_frame(Capture* capture = nullptr);

  private:
    struct Impl;
    std::unique_ptr<Impl> m;
};

}  // namespace fovea::client::view
