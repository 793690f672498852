#include "client/app/view/window.hpp"

#define GLFW_INCLUDE_NONE
#include <GL/gl.h>
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl2.h>
#include <imgui.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <utility>

namespace fovea::client::view {

namespace {

constexpr std::array<std::pair<Key, const char*>, 19> key_names{{
    {Key::view1, "1"},
    {Key::view2, "2"},
    {Key::view3, "3"},
    {Key::view4, "4"},
    {Key::view5, "5"},
    {Key::view6, "6"},
    {Key::reset_view, "0"},
    {Key::crosshair, "C"},
    {Key::layout, "L"},
    {Key::tf, "T"},
    {Key::emphasis, "E"},
    {Key::filter, "F"},
    {Key::renderer, "R"},
    {Key::plus, "PLUS"},
    {Key::minus, "MINUS"},
    {Key::bandwidth, "B"},
    {Key::screenshot, "S"},
    {Key::help, "H"},
    {Key::escape, "ESC"},
}};

// The panel needs some height for its lines even next to a small image.
constexpr int panel_min_height = 600;

std::optional<Key> key_of_glfw(int key) {
    switch (key) {
        case GLFW_KEY_1:
        case GLFW_KEY_KP_1:
            return Key::view1;
        case GLFW_KEY_2:
        case GLFW_KEY_KP_2:
            return Key::view2;
        case GLFW_KEY_3:
        case GLFW_KEY_KP_3:
            return Key::view3;
        case GLFW_KEY_4:
        case GLFW_KEY_KP_4:
            return Key::view4;
        case GLFW_KEY_5:
        case GLFW_KEY_KP_5:
            return Key::view5;
        case GLFW_KEY_6:
        case GLFW_KEY_KP_6:
            return Key::view6;
        case GLFW_KEY_0:
        case GLFW_KEY_KP_0:
            return Key::reset_view;
        case GLFW_KEY_C:
            return Key::crosshair;
        case GLFW_KEY_L:
            return Key::layout;
        case GLFW_KEY_T:
            return Key::tf;
        case GLFW_KEY_E:
            return Key::emphasis;
        case GLFW_KEY_F:
            return Key::filter;
        case GLFW_KEY_R:
            return Key::renderer;
        // '+' shares its key with '=' on most layouts.
        case GLFW_KEY_EQUAL:
        case GLFW_KEY_KP_ADD:
            return Key::plus;
        case GLFW_KEY_MINUS:
        case GLFW_KEY_KP_SUBTRACT:
            return Key::minus;
        case GLFW_KEY_B:
            return Key::bandwidth;
        case GLFW_KEY_S:
            return Key::screenshot;
        case GLFW_KEY_H:
            return Key::help;
        case GLFW_KEY_ESCAPE:
            return Key::escape;
        default:
            return std::nullopt;
    }
}

}  // namespace

std::optional<Key> parse_key(const std::string& name) {
    std::string upper = name;
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (upper == "+") upper = "PLUS";
    if (upper == "-") upper = "MINUS";
    if (upper == "ESCAPE") upper = "ESC";
    for (const auto& [key, text] : key_names)
        if (upper == text) return key;
    return std::nullopt;
}

std::string to_string(Key key) {
    for (const auto& [k, text] : key_names)
        if (k == key) return text;
    return "?";
}

struct Window::Impl {
    GLFWwindow* window = nullptr;
    int image_w = 0, image_h = 0, panel_w = 0;
    GLuint texture = 0;
    int texture_w = 0, texture_h = 0;
    std::vector<InputEvent> events;
    // The button held since a press over the image (-1: none), where it went down, and
    // whether the cursor has left the click slop since.
    int held = -1;
    double press_x = 0, press_y = 0;
    bool dragged = false;

    int window_w() const { return image_w + panel_w; }
    int window_h() const { return panel_w > 0 ? std::max(image_h, panel_min_height) : image_h; }
    bool over_image(double x, double y) const {
        return x >= 0 && y >= 0 && x < image_w && y < image_h;
    }

    static Impl& of(GLFWwindow* w) { return *static_cast<Impl*>(glfwGetWindowUserPointer(w)); }

    static void on_key(GLFWwindow* w, int key, int, int action, int) {
        if (action == GLFW_RELEASE) return;
        Impl& self = of(w);
        if (ImGui::GetIO().WantCaptureKeyboard) return;
        const auto k = key_of_glfw(key);
        // Held keys repeat only where repeating means something: the stop rate.
        if (!k || (action == GLFW_REPEAT && *k != Key::plus && *k != Key::minus)) return;
        self.events.push_back({InputEvent::Kind::key, *k, 0, 0});
    }

    static void on_button(GLFWwindow* w, int button, int action, int mods) {
        const int b = button == GLFW_MOUSE_BUTTON_LEFT    ? 0
                      : button == GLFW_MOUSE_BUTTON_RIGHT ? 1
                                                          : -1;
        if (b < 0) return;
        Impl& self = of(w);
        double x = 0, y = 0;
        glfwGetCursorPos(w, &x, &y);
        InputEvent e;
        e.x = x;
        e.y = y;
        e.button = b;
        e.shift = (mods & GLFW_MOD_SHIFT) != 0;
        if (action == GLFW_PRESS) {
            if (self.held >= 0 || !self.over_image(x, y) || ImGui::GetIO().WantCaptureMouse) return;
            self.held = b;
            self.press_x = x;
            self.press_y = y;
            self.dragged = false;
            e.kind = InputEvent::Kind::press;
            self.events.push_back(e);
        } else if (action == GLFW_RELEASE && b == self.held) {
            self.held = -1;
            e.kind = InputEvent::Kind::release;
            self.events.push_back(e);
            if (b == 0 && !self.dragged &&
                std::hypot(x - self.press_x, y - self.press_y) < click_slop_px) {
                e.kind = InputEvent::Kind::click;
                e.x = self.press_x;
                e.y = self.press_y;
                self.events.push_back(e);
            }
        }
    }

    static void on_cursor(GLFWwindow* w, double x, double y) {
        Impl& self = of(w);
        if (self.held < 0) return;
        if (std::hypot(x - self.press_x, y - self.press_y) >= click_slop_px) self.dragged = true;
        InputEvent e;
        e.kind = InputEvent::Kind::move;
        e.x = x;
        e.y = y;
        e.button = self.held;
        self.events.push_back(e);
    }

    // Only the user's resizes: set_image_size's own request comes back with the size asked.
    static void on_resize(GLFWwindow* w, int width, int height) {
        Impl& self = of(w);
        if (width == self.window_w() && height == self.window_h()) return;
        self.image_w = std::max(1, width - self.panel_w);
        self.image_h = std::max(1, height);
        InputEvent e;
        e.kind = InputEvent::Kind::resize;
        e.x = self.image_w;
        e.y = self.image_h;
        self.events.push_back(e);
    }

    static void on_scroll(GLFWwindow* w, double, double dy) {
        Impl& self = of(w);
        double x = 0, y = 0;
        glfwGetCursorPos(w, &x, &y);
        if (dy == 0 || !self.over_image(x, y) || ImGui::GetIO().WantCaptureMouse) return;
        InputEvent e;
        e.kind = InputEvent::Kind::scroll;
        e.x = x;
        e.y = y;
        e.wheel = dy;
        self.events.push_back(e);
    }
};

Window::Window(int width, int height, int panel_width, const std::string& title)
    : m(std::make_unique<Impl>()) {
    m->image_w = std::max(1, width);
    m->image_h = std::max(1, height);
    m->panel_w = std::max(0, panel_width);
    if (!glfwInit()) throw NoDisplay("GLFW cannot start");
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 2);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 1);
    glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
    m->window = glfwCreateWindow(m->window_w(), m->window_h(), title.c_str(), nullptr, nullptr);
    if (!m->window) {
        glfwTerminate();
        throw NoDisplay("no window with an OpenGL 2.1 context");
    }
    glfwMakeContextCurrent(m->window);
    // The app paces itself (about 60 Hz); a blocking swap would tie it to a display that
    // Xvfb does not have.
    glfwSwapInterval(0);
    glfwSetWindowUserPointer(m->window, m.get());
    // Ours first: ImGui's backend chains to the callbacks installed before it.
    glfwSetKeyCallback(m->window, &Impl::on_key);
    glfwSetMouseButtonCallback(m->window, &Impl::on_button);
    glfwSetCursorPosCallback(m->window, &Impl::on_cursor);
    glfwSetScrollCallback(m->window, &Impl::on_scroll);
    glfwSetWindowSizeCallback(m->window, &Impl::on_resize);
    // ImGui with or without the panel: it also draws the overlays over the picture.
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to the user's files
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(m->window, true);
    ImGui_ImplOpenGL2_Init();
    glGenTextures(1, &m->texture);
}

Window::~Window() {
    if (m->texture) glDeleteTextures(1, &m->texture);
    ImGui_ImplOpenGL2_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(m->window);
    glfwTerminate();
}

void Window::set_image_size(int width, int height) {
    width = std::max(1, width);
    height = std::max(1, height);
    if (width == m->image_w && height == m->image_h) return;
    m->image_w = width;
    m->image_h = height;
    glfwSetWindowSize(m->window, m->window_w(), m->window_h());
}

int Window::image_width() const { return m->image_w; }
int Window::image_height() const { return m->image_h; }
bool Window::should_close() const { return glfwWindowShouldClose(m->window); }

void Window::poll() { glfwPollEvents(); }

std::vector<InputEvent> Window::take_events() { return std::exchange(m->events, {}); }

void Window::set_picture(int width, int height, const std::vector<std::uint8_t>& rgb) {
    if (width <= 0 || height <= 0 || rgb.size() != std::size_t(3) * width * height) return;
    glBindTexture(GL_TEXTURE_2D, m->texture);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    if (width != m->texture_w || height != m->texture_h) {
        // Nearest, so each window pixel shows one image pixel unchanged (at scale 1); linear
        // when a larger picture is scaled down.
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, width, height, 0, GL_RGB, GL_UNSIGNED_BYTE,
                     rgb.data());
        m->texture_w = width;
        m->texture_h = height;
    } else {
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE,
                        rgb.data());
    }
}

Placement Window::placement() const {
    Placement p;
    if (m->texture_w <= 0 || m->texture_h <= 0) return p;
    p.width = m->texture_w;
    p.height = m->texture_h;
    p.scale = std::min({1.0, double(m->image_w) / p.width, double(m->image_h) / p.height});
    // Whole pixels at scale 1, so each window pixel shows one picture pixel.
    p.x = std::floor(0.5 * (m->image_w - p.scale * p.width));
    p.y = std::floor(0.5 * (m->image_h - p.scale * p.height));
    return p;
}

void Window::begin_frame() {
    ImGui_ImplOpenGL2_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
}

ImDrawList* Window::overlay_draw_list() { return ImGui::GetBackgroundDrawList(); }

void Window::end_frame(Capture* capture) {
    int fb_w = 0, fb_h = 0, win_w = 0, win_h = 0;
    glfwGetFramebufferSize(m->window, &fb_w, &fb_h);
    glfwGetWindowSize(m->window, &win_w, &win_h);
    glViewport(0, 0, fb_w, fb_h);
    glClearColor(0.12f, 0.12f, 0.12f, 1.f);
    glClear(GL_COLOR_BUFFER_BIT);
    // Window pixels, y down, as the image's rows.
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(0, std::max(1, win_w), std::max(1, win_h), 0, -1, 1);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    if (m->texture_w > 0) {
        const Placement p = placement();
        const auto x0 = static_cast<float>(p.x), y0 = static_cast<float>(p.y);
        const auto x1 = static_cast<float>(p.x + p.scale * p.width);
        const auto y1 = static_cast<float>(p.y + p.scale * p.height);
        // The image area's background (the panel side keeps the clear colour).
        glColor3f(0, 0, 0);
        glBegin(GL_QUADS);
        glVertex2f(0, 0);
        glVertex2f(float(m->image_w), 0);
        glVertex2f(float(m->image_w), float(m->image_h));
        glVertex2f(0, float(m->image_h));
        glEnd();
        glColor3f(1, 1, 1);
        glEnable(GL_TEXTURE_2D);
        glBindTexture(GL_TEXTURE_2D, m->texture);
        glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
        glBegin(GL_QUADS);
        glTexCoord2f(0, 0);
        glVertex2f(x0, y0);
        glTexCoord2f(1, 0);
        glVertex2f(x1, y0);
        glTexCoord2f(1, 1);
        glVertex2f(x1, y1);
        glTexCoord2f(0, 1);
        glVertex2f(x0, y1);
        glEnd();
        glDisable(GL_TEXTURE_2D);
    }
    ImGui::Render();
    ImGui_ImplOpenGL2_RenderDrawData(ImGui::GetDrawData());
    if (capture) {
        capture->width = fb_w;
        capture->height = fb_h;
        capture->rgb.assign(std::size_t(3) * fb_w * fb_h, 0);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadBuffer(GL_BACK);
        glReadPixels(0, 0, fb_w, fb_h, GL_RGB, GL_UNSIGNED_BYTE, capture->rgb.data());
        // OpenGL's rows start at the bottom.
        const std::size_t row = std::size_t(3) * fb_w;
        std::vector<std::uint8_t> tmp(row);
        for (int y = 0; y < fb_h / 2; ++y) {
            std::uint8_t* a = capture->rgb.data() + row * y;
            std::uint8_t* b = capture->rgb.data() + row * (fb_h - 1 - y);
            std::memcpy(tmp.data(), a, row);
            std::memcpy(a, b, row);
            std::memcpy(b, tmp.data(), row);
        }
    }
    glfwSwapBuffers(m->window);
}

}  // namespace fovea::client::view
