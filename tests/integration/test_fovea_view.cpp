// fovea-view run as a process against a real fovea-server (issue 6), under an Xvfb this test
// starts itself with Mesa's software OpenGL: a scripted session (click to fovea, view and TF
// keys, screenshots equal to what fovea-client renders), and the error without a display.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <optional>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include "client/io/image_io.hpp"
#include "client/render/oblique_renderer.hpp"
#include "client/render/view.hpp"
#include "client/render/world_view.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/fake_server.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// An X server of our own on a free display number; killed on destruction.
class Xvfb {
  public:
    Xvfb() {
        std::mt19937 rng(static_cast<std::uint32_t>(::getpid()) ^
                         static_cast<std::uint32_t>(
                             std::chrono::steady_clock::now().time_since_epoch().count()));
        for (int attempt = 0; attempt < 8 && m_pid < 0; ++attempt) {
            const int display = 100 + static_cast<int>(rng() % 800);
            const std::string socket = "/tmp/.X11-unix/X" + std::to_string(display);
            if (fs::exists("/tmp/.X" + std::to_string(display) + "-lock") || fs::exists(socket))
                continue;
            // Built before the fork: the child only redirects and execs.
            const std::string name = std::string(":").append(std::to_string(display));
            const pid_t pid = ::fork();
            if (pid == 0) {
                std::freopen("/dev/null", "w", stdout);
                std::freopen("/dev/null", "w", stderr);
                ::execlp("Xvfb", "Xvfb", name.c_str(), "-screen", "0", "1280x1024x24", "-nolisten",
                         "tcp", static_cast<char*>(nullptr));
                ::_exit(127);
            }
            // Ready once its socket exists; gone if it exited (display taken, no Xvfb).
            for (int i = 0; i < 200; ++i) {
                int status = 0;
                if (::waitpid(pid, &status, WNOHANG) == pid) break;
                if (fs::exists(socket)) {
                    m_pid = pid;
                    m_display = name;
                    break;
                }
                std::this_thread::sleep_for(50ms);
            }
            if (m_pid < 0) {
                ::kill(pid, SIGKILL);
                ::waitpid(pid, nullptr, 0);
            }
        }
    }
    ~Xvfb() {
        if (m_pid > 0) {
            ::kill(m_pid, SIGTERM);
            ::waitpid(m_pid, nullptr, 0);
        }
    }
    Xvfb(const Xvfb&) = delete;
    Xvfb& operator=(const Xvfb&) = delete;
    bool running() const { return m_pid > 0; }
    const std::string& display() const { return m_display; }

  private:
    pid_t m_pid = -1;
    std::string m_display;
};

struct ProcessRun {
    int code = -1;
    std::string out, err;
};

// Runs `command` through the shell with `env` before it; captures both streams.
ProcessRun run_process(const std::string& env, const std::string& command) {
    TempDir tmp;
#if defined(__SANITIZE_ADDRESS__)
    // Mesa's software GL driver leaks ~112 bytes and is unloaded before LSan looks, so its
    // frames have no module to suppress by; everything else ASan checks stays on.
    const std::string sanitizer_env = " ASAN_OPTIONS=${ASAN_OPTIONS:-}:detect_leaks=0";
#else
    const std::string sanitizer_env;
#endif
    const std::string cmd = env + sanitizer_env + " timeout 180 " + command + " >" +
                            (tmp / "out").string() + " 2>" + (tmp / "err").string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(tmp / "out"), slurp(tmp / "err")};
}

float max_channel(const client::Image& image) {
    float m = 0;
    for (float v : image.rgb) m = std::max(m, v);
    return m;
}

// The largest 8-bit difference between two images of one size; -1 when the sizes differ.
// The largest 8-bit channel difference between two pictures of one size (a size mismatch
// fails the test: it is never what an equality check means).
int worst_difference(const client::Image& a, const client::Image& b) {
    EXPECT_EQ(a.width, b.width) << "image widths differ";
    EXPECT_EQ(a.height, b.height) << "image heights differ";
    if (a.width != b.width || a.height != b.height) return 0;
    const auto x = client::to_rgb8(a), y = client::to_rgb8(b);
    int worst = 0;
    for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::abs(x[i] - y[i]));
    return worst;
}

// Whether a change shows: two pictures, neither blank, that differ in size (a turned box
// projects to another rectangle) or in some 8-bit value.
bool pictures_differ(const client::Image& a, const client::Image& b) {
    const auto shows = [](const client::Image& i) {
        return std::any_of(i.rgb.begin(), i.rgb.end(), [](float v) { return v > 0.05f; });
    };
    EXPECT_TRUE(shows(a) && shows(b)) << "a blank picture cannot show a change";
    if (a.width != b.width || a.height != b.height) return true;
    return worst_difference(a, b) > 0;
}

class FoveaView : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        s_data = new TempDir();
        fs::create_symlink(require_dataset("ch2.nii.gz"), *s_data / "ch2.nii.gz");
        s_server = new ServerProcess(FOVEA_SERVER_PATH, {"--data", s_data->path().string()});
        s_xvfb = new Xvfb();
    }
    static void TearDownTestSuite() {
        delete s_xvfb;
        delete s_server;
        delete s_data;
    }
    static std::string server_arg() {
        return "--server 127.0.0.1:" + std::to_string(s_server->port());
    }
    /// Runs fovea-view on the suite's server and display with `args`, playing `script`.
    static ProcessRun run_view(const std::string& args, const fs::path& script) {
        return run_process("DISPLAY=" + s_xvfb->display() + " LIBGL_ALWAYS_SOFTWARE=1",
                           std::string(FOVEA_VIEW_PATH) + " " + server_arg() + " " + args +
                               " --script " + script.string());
    }
    static TempDir* s_data;
    static ServerProcess* s_server;
    static Xvfb* s_xvfb;
};
TempDir* FoveaView::s_data = nullptr;
ServerProcess* FoveaView::s_server = nullptr;
Xvfb* FoveaView::s_xvfb = nullptr;

TEST_F(FoveaView, ScriptedSessionPicksInTheBrainAndMatchesTheHeadlessClient) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    const common::Volume ch2 = common::load_volume(require_dataset("ch2.nii.gz").string());
    const client::ViewGeometry geometry(ch2.dims(), ch2.spacing(), client::ViewAxis::pos_x, 256);
    TempDir tmp;
    std::ofstream(tmp / "script") << "wait 3000\n"
                                  << "screenshot " << (tmp / "a.png").string()
                                  << "\n"
                                  // The picture sits centred in the 256² image area.
                                  << "click " << geometry.width() / 2 << " "
                                  << (256 - geometry.height()) / 2 + geometry.height() / 2 << "\n"
                                  << "wait 3000\n"
                                  << "screenshot " << (tmp / "b.png").string() << "\n"
                                  << "key 3\n"
                                  << "wait 1500\n"
                                  << "screenshot " << (tmp / "c.png").string() << "\n"
                                  << "key T\n"
                                  << "wait 1500\n"
                                  << "screenshot " << (tmp / "d.png").string() << "\n"
                                  << "key PLUS\n"
                                  << "key B\n"
                                  << "quit\n";
    const ProcessRun r = run_view("--dataset ch2 --no-panel --size 256", tmp / "script");
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    // + and B reach the server as the stream's new limits. From "no limit", + stops one rate
    // above what was complete then (never at rate 1 once the stream is past it).
    const std::smatch plus = [&] {
        std::smatch m;
        std::regex_search(r.out, m, std::regex("limits stop_rate=([0-9]+) bandwidth_bps=0"));
        return m;
    }();
    ASSERT_FALSE(plus.empty()) << r.out;
    EXPECT_GT(std::stoi(plus[1].str()), 1) << r.out;
    EXPECT_NE(r.out.find("limits stop_rate=" + plus[1].str() + " bandwidth_bps=100000000"),
              std::string::npos)
        << r.out;

    // Every action is logged with its time.
    EXPECT_NE(r.out.find(" ms] click "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" ms] quit"), std::string::npos) << r.out;

    const client::Image a = client::read_image(tmp / "a.png");
    EXPECT_GT(max_channel(a), 0.1f) << "the first screenshot is not blank";

    // The last fovea logged is the click's, inside the brain.
    const std::regex fovea_line(R"(^fovea (\d+),(\d+),(\d+)$)");
    std::istringstream lines(r.out);
    std::string line;
    std::vector<common::Position3> foveas;
    for (std::smatch m; std::getline(lines, line);) {
        if (std::regex_match(line, m, fovea_line))
            foveas.push_back({std::stoll(m[1]), std::stoll(m[2]), std::stoll(m[3])});
    }
    ASSERT_GE(foveas.size(), 2u) << "the start fovea and the click's\n" << r.out;
    const common::Position3 picked = foveas.back();
    EXPECT_GT(ch2.value_at(picked[0], picked[1], picked[2]), 20.0)
        << "picked " << picked[0] << "," << picked[1] << "," << picked[2];

    // The server saw the move (its session line comes once the client has closed).
    bool moved = false;
    for (int i = 0; i < 100 && !moved; ++i) {
        moved = s_server->log().find(", 1 fovea moves (1 applied)") != std::string::npos;
        if (!moved) std::this_thread::sleep_for(50ms);
    }
    EXPECT_TRUE(moved) << s_server->log();

    const client::Image b = client::read_image(tmp / "b.png");
    const client::Image c = client::read_image(tmp / "c.png");
    const client::Image d = client::read_image(tmp / "d.png");
    EXPECT_TRUE(pictures_differ(b, c)) << "the view key changes the image";
    EXPECT_TRUE(pictures_differ(c, d)) << "the TF key changes the image";

    // The same complete stream and fovea through fovea-client gives the same picture.
    TempDir out;
    const std::string fovea = std::to_string(picked[0]) + "," + std::to_string(picked[1]) + "," +
                              std::to_string(picked[2]);
    const ProcessRun headless =
        run_process("", std::string(FOVEA_CLIENT_PATH) + " " + server_arg() +
                            " --dataset ch2 --size 256 --emphasis off --fovea " + fovea +
                            " --out " + out.path().string());
    ASSERT_EQ(headless.code, 0) << headless.err;
    const client::Image final_image = client::read_image(out / "final.png");
    EXPECT_LE(worst_difference(final_image, b), 1)
        << "8-bit difference from fovea-client's final.png";
}

// A `view …` or `pick …` line's view, as the app logs it (%.17g: the same Camera).
struct LoggedView {
    client::WorldView view;
    std::size_t line = 0;  // its line number in the output
};

std::optional<client::WorldView> parse_view(const std::string& text) {
    static const std::regex view_text(
        R"(az=(\S+),el=(\S+),roll=(\S+) zoom=(\S+) pan=(\S+),(\S+) direction=(\S+),(\S+),(\S+) )"
        R"(up=(\S+),(\S+),(\S+) name=.*$)");
    std::smatch m;
    if (!std::regex_search(text, m, view_text)) return std::nullopt;
    client::WorldView v;
    v.az_deg = std::stod(m[1]);
    v.el_deg = std::stod(m[2]);
    v.roll_deg = std::stod(m[3]);
    v.zoom = std::stod(m[4]);
    v.pan_right_mm = std::stod(m[5]);
    v.pan_up_mm = std::stod(m[6]);
    v.direction = {std::stod(m[7]), std::stod(m[8]), std::stod(m[9])};
    v.up = {std::stod(m[10]), std::stod(m[11]), std::stod(m[12])};
    return v;
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

// The first line at or after `from` that contains `what`; lines.size() when none does.
std::size_t find_line(const std::vector<std::string>& lines, const std::string& what,
                      std::size_t from = 0) {
    for (std::size_t i = from; i < lines.size(); ++i)
        if (lines[i].find(what) != std::string::npos) return i;
    return lines.size();
}

// The last `view …` line in [from, to).
std::optional<client::WorldView> last_view(const std::vector<std::string>& lines, std::size_t from,
                                           std::size_t to) {
    std::optional<client::WorldView> v;
    for (std::size_t i = from; i < std::min(to, lines.size()); ++i)
        if (lines[i].rfind("view ", 0) == 0) v = parse_view(lines[i]);
    return v;
}

// Distance (grid units) from point p to the line g0 + t·e.
double distance_to_line(const common::Vec3& g0, const common::Vec3& e, const common::Vec3& p) {
    const common::Vec3 w{p[0] - g0[0], p[1] - g0[1], p[2] - g0[2]};
    const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
    const double t = (w[0] * e[0] + w[1] * e[1] + w[2] * e[2]) / ee;
    const common::Vec3 q{w[0] - t * e[0], w[1] - t * e[1], w[2] - t * e[2]};
    return std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
}

// Mouse (issue 10): a left-drag turns the view, the wheel zooms, a shift-drag pans so the
// picture follows the mouse, a click after all that picks a voxel on that pixel's ray, and
// the view keys snap (keeping the zoom) and reset.
TEST_F(FoveaView, DragTurnsWheelZoomsShiftDragPansAndAClickPicksAlongTheObliqueRay) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    const common::Volume ch2 = common::load_volume(require_dataset("ch2.nii.gz").string());
    TempDir tmp;
    std::ofstream(tmp / "script") << "wait 2500\n"
                                  << "screenshot " << (tmp / "a.png").string() << "\n"
                                  << "drag 128 128 188 148 300\n"
                                  << "screenshot " << (tmp / "b.png").string() << "\n"
                                  << "wheel 2\n"
                                  << "drag 128 128 148 128 200 shift\n"
                                  << "screenshot " << (tmp / "c.png").string() << "\n"
                                  << "click 100 140\n"
                                  << "wait 1500\n"
                                  << "key 3\n"
                                  << "key 0\n"
                                  << "quit\n";
    const ProcessRun r = run_view("--dataset ch2 --no-panel --size 256", tmp / "script");
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    const auto lines = lines_of(r.out);
    const std::size_t drag = find_line(lines, "] drag 128 128 188 148");
    const std::size_t wheel = find_line(lines, "] wheel 2", drag);
    const std::size_t pan = find_line(lines, "] drag 128 128 148 128 200 shift", wheel);
    const std::size_t pick = find_line(lines, "pick pixel=", pan);
    const std::size_t key3 = find_line(lines, "] key 3", pick);
    const std::size_t key0 = find_line(lines, "] key 0", key3);
    ASSERT_LT(key0, lines.size()) << "every action logged in order\n" << r.out;

    // The start view is +x; the drag turns it (the log says by how much).
    const auto start = last_view(lines, 0, drag);
    ASSERT_TRUE(start) << r.out;
    EXPECT_EQ(start->direction, (common::Vec3{1, 0, 0}));
    const auto turned = last_view(lines, drag, wheel);
    ASSERT_TRUE(turned) << "a view line after the drag\n" << r.out;
    EXPECT_GT(std::max(std::abs(turned->az_deg), std::abs(turned->el_deg)), 5.0) << r.out;
    EXPECT_EQ(turned->zoom, 1);
    EXPECT_NE(r.out.find("ui_fps_while_dragging "), std::string::npos) << r.out;
    const client::Image a = client::read_image(tmp / "a.png");
    const client::Image b = client::read_image(tmp / "b.png");
    EXPECT_GT(max_channel(a), 0.1f);
    EXPECT_TRUE(pictures_differ(a, b)) << "the drag changes the picture";

    // Two notches zoom by 1.1².
    const auto zoomed = last_view(lines, wheel, pan);
    ASSERT_TRUE(zoomed) << r.out;
    EXPECT_NEAR(zoomed->zoom, 1.21, 1e-12);
    EXPECT_EQ(zoomed->direction, turned->direction);

    // 20 window pixels right (one per picture pixel at --size 256): the picture follows, so
    // the window centre moves 20 of the camera's pixels left.
    const auto panned = last_view(lines, pan, pick);
    ASSERT_TRUE(panned) << r.out;
    const client::Camera zoomed_camera(ch2.dims(), ch2.affine(), *zoomed, 256);
    EXPECT_NEAR(panned->pan_right_mm, -20 * zoomed_camera.pixel_mm_x(), 1e-9);
    EXPECT_EQ(panned->pan_up_mm, 0);
    EXPECT_EQ(panned->zoom, zoomed->zoom);
    const client::Image c = client::read_image(tmp / "c.png");
    EXPECT_TRUE(pictures_differ(b, c)) << "zoom and pan change the picture";

    // The click: logged with the picture's view, then the fovea it picked.
    std::smatch m;
    ASSERT_TRUE(
        std::regex_search(lines[pick], m, std::regex(R"(pick pixel=(\d+),(\d+) size=256 )")))
        << lines[pick];
    const int px = std::stoi(m[1]), py = std::stoi(m[2]);
    const auto clicked = parse_view(lines[pick]);
    ASSERT_TRUE(clicked) << lines[pick];
    EXPECT_EQ(clicked->direction, panned->direction) << "the click sees the panned picture";
    EXPECT_EQ(clicked->pan_right_mm, panned->pan_right_mm);
    std::optional<common::Position3> picked;
    const std::regex fovea_line(R"(^fovea (\d+),(\d+),(\d+)$)");
    for (std::size_t i = pick; i < key3; ++i) {
        if (std::regex_match(lines[i], m, fovea_line))
            picked = common::Position3{std::stoll(m[1]), std::stoll(m[2]), std::stoll(m[3])};
    }
    ASSERT_TRUE(picked) << "the click picks a voxel\n" << r.out;
    EXPECT_GT(ch2.value_at((*picked)[0], (*picked)[1], (*picked)[2]), 20.0);

    // The picked voxel lies on the clicked pixel's ray in that view: its centre within about
    // one voxel of the ray (a voxel the ray crosses has its centre within √3/2).
    const common::Vec3 gamma{double((*picked)[0]) + 0.5, double((*picked)[1]) + 0.5,
                             double((*picked)[2]) + 0.5};
    const auto ray_distance = [&](const client::WorldView& view) {
        const client::Camera camera(ch2.dims(), ch2.affine(), view, 256);
        const double x = px + 0.5 + client::pixel_tie_nudge, y = py + 0.5 + client::pixel_tie_nudge;
        double t0 = 0, t1 = 0;
        EXPECT_TRUE(client::clip_ray_to_box(camera.ray_origin(x, y), camera.ray_direction(),
                                            camera.depth_mm(), ch2.dims(), t0, t1));
        return distance_to_line(camera.ray_origin(x, y), camera.ray_direction(), gamma);
    };
    EXPECT_LE(ray_distance(*clicked), 1.0);
    // The check tells views apart: the same pixel without the zoom and pan is another ray.
    client::WorldView unpanned = *clicked;
    unpanned.zoom = 1;
    unpanned.pan_right_mm = unpanned.pan_up_mm = 0;
    EXPECT_GT(ray_distance(unpanned), 3.0);

    // Key 3 snaps to anterior keeping the zoom and pan; key 0 is the --view again.
    const auto anterior = last_view(lines, key3, key0);
    ASSERT_TRUE(anterior) << r.out;
    EXPECT_EQ(anterior->direction, (common::Vec3{0, -1, 0}));
    EXPECT_EQ(anterior->zoom, panned->zoom);
    EXPECT_EQ(anterior->pan_right_mm, panned->pan_right_mm);
    const auto reset = last_view(lines, key0, lines.size());
    ASSERT_TRUE(reset) << r.out;
    EXPECT_EQ(reset->direction, (common::Vec3{1, 0, 0}));
    EXPECT_EQ(reset->up, (common::Vec3{0, 0, 1}));
    EXPECT_EQ(reset->zoom, 1);
    EXPECT_EQ(reset->pan_right_mm, 0);
    EXPECT_EQ(reset->pan_up_mm, 0);
}

// With the panel the window is captured: orientation letters at the picture's edges, and
// C draws the fovea crosshair at the fovea's projection.
TEST_F(FoveaView, OverlaysShowTheOrientationAndCTogglesTheFoveaCrosshair) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    const common::Volume ch2 = common::load_volume(require_dataset("ch2.nii.gz").string());
    TempDir tmp;
    std::ofstream(tmp / "script") << "wait 1500\n"
                                  << "screenshot " << (tmp / "a.png").string() << "\n"
                                  << "key C\n"
                                  << "screenshot " << (tmp / "b.png").string() << "\n"
                                  << "quit\n";
    const ProcessRun r = run_view("--dataset ch2 --fovea 60,150,110 --size 256", tmp / "script");
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    const client::Image a = client::read_image(tmp / "a.png");
    const client::Image b = client::read_image(tmp / "b.png");
    ASSERT_EQ(a.width, b.width);
    // Pixels of about a colour in a window box.
    const auto count = [](const client::Image& im, int x0, int y0, int x1, int y1,
                          std::array<int, 3> rgb) {
        const auto px = client::to_rgb8(im);
        int n = 0;
        for (int y = std::max(0, y0); y < std::min(im.height, y1); ++y)
            for (int x = std::max(0, x0); x < std::min(im.width, x1); ++x) {
                const std::size_t i = 3 * (std::size_t(y) * im.width + x);
                int worst = 0;
                for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(px[i + k] - rgb[k]));
                n += worst <= 40;
            }
        return n;
    };
    // +x view at 256: the picture (256 × h) centred in the 256² area; its left edge is the
    // world's −right = +y, anterior: an "A" in the letters' yellow there.
    const client::Camera camera(ch2.dims(), ch2.affine(), client::parse_world_view("+x"), 256);
    const int top = (256 - camera.height()) / 2;
    const int mid = top + camera.height() / 2;
    const std::array<int, 3> yellow{255, 235, 120}, cyan{80, 255, 255};
    EXPECT_GT(count(a, 0, mid - 12, 20, mid + 12, yellow), 3) << "the A at the left edge";
    EXPECT_GT(count(a, 236, mid - 12, 256, mid + 12, yellow), 3) << "the P at the right edge";
    // The crosshair at Camera::project of the fovea's γ, only after C.
    const common::Vec3 at = camera.project({60.5, 150.5, 110.5});
    const int cx = int(at[0]), cy = top + int(at[1]);
    EXPECT_EQ(count(a, cx - 14, cy - 14, cx + 15, cy + 15, cyan), 0);
    EXPECT_GT(count(b, cx - 14, cy - 14, cx + 15, cy + 15, cyan), 10)
        << "crosshair at " << cx << "," << cy;
    EXPECT_EQ(count(b, cx + 30, cy - 14, cx + 60, cy + 15, cyan), 0) << "and only there";
}

// What a pane shows: a picture scaled to fit (nearest), centred in whole pixels — the rule the
// layouts state, written out here from that statement.
struct PaneFit {
    int x = 0, y = 0, shown_w = 0, shown_h = 0;
    double scale = 1;
    PaneFit(int pane_x, int pane_y, int pane_w, int pane_h, int w, int h, bool upscale) {
        scale = std::min(double(pane_w) / w, double(pane_h) / h);
        if (!upscale) scale = std::min(1.0, scale);
        // Rounded up: the picture's last row and column show.
        shown_w = std::min(pane_w, int(std::ceil(w * scale - 1e-9)));
        shown_h = std::min(pane_h, int(std::ceil(h * scale - 1e-9)));
        x = pane_x + (pane_w - shown_w) / 2;
        y = pane_y + (pane_h - shown_h) / 2;
    }
    int source(int canvas, int origin, int size) const {
        return std::min(size - 1, int((canvas - origin + 0.5) / scale));
    }
};

// The largest difference between `pane`'s part of a screenshot and `picture` painted by PaneFit.
int pane_difference(const client::Image& shot, const client::Image& picture, const PaneFit& f) {
    const auto s = client::to_rgb8(shot), p = client::to_rgb8(picture);
    int worst = 0;
    for (int y = f.y; y < f.y + f.shown_h; ++y)
        for (int x = f.x; x < f.x + f.shown_w; ++x) {
            const int px = f.source(x, f.x, picture.width), py = f.source(y, f.y, picture.height);
            for (int k = 0; k < 3; ++k)
                worst = std::max(worst, std::abs(int(s[3 * (std::size_t(y) * shot.width + x) + k]) -
                                                 int(p[3 * (std::size_t(py) * picture.width + px) + k])));
        }
    return worst;
}

// The four-up layout (3D Slicer's): axial top left, 3-D top right, sagittal bottom left, coronal
// bottom right. Each pane shows what fovea-client writes for the same stream and fovea (the 3-D
// picture at the pane's size, the slices of --slices); a click in the axial slice moves the fovea
// to the voxel under it — radiological, so left of centre is the patient's right (+x) — and the
// wheel over the coronal slice steps one voxel through it; L goes on to the axial layout.
TEST_F(FoveaView, FourUpShowsTheSlicesAndAClickInOneMovesTheFovea) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    const common::Volume ch2 = common::load_volume(require_dataset("ch2.nii.gz").string());
    // The axial slice of ch2 (181 × 217 pixels at 1 mm) fills its 128² pane by height.
    const PaneFit axial(0, 0, 128, 128, 181, 217, true);
    const int click_x = axial.x + axial.shown_w / 4, click_y = axial.y + axial.shown_h / 3;
    TempDir tmp;
    std::ofstream(tmp / "script") << "wait done\n"
                                  << "screenshot " << (tmp / "a.png").string() << "\n"
                                  << "click " << click_x << " " << click_y << "\n"
                                  << "wait 500\n"
                                  << "wheel 1\n"  // over the canvas centre: the coronal pane
                                  << "wait 500\n"
                                  << "key L\n"
                                  // Once the axial layout is on the screen, a drag across it.
                                  << "screenshot " << (tmp / "b.png").string() << "\n"
                                  << "drag 60 60 200 180 400\n"
                                  << "screenshot " << (tmp / "c.png").string() << "\n"
                                  << "quit\n";
    const ProcessRun r =
        run_view("--dataset ch2 --fovea 90,108,90 --layout four-up --no-panel --size 256",
                 tmp / "script");
    ASSERT_EQ(r.code, 0) << r.out << r.err;

    TempDir out;
    const ProcessRun headless =
        run_process("", std::string(FOVEA_CLIENT_PATH) + " " + server_arg() +
                            " --dataset ch2 --size 128 --emphasis off --slices --fovea 90,108,90"
                            " --out " + out.path().string());
    ASSERT_EQ(headless.code, 0) << headless.err;
    const client::Image a = client::read_image(tmp / "a.png");
    ASSERT_EQ(a.width, 256);
    ASSERT_EQ(a.height, 256);
    // fovea-client with the window's own words writes the very canvas the window showed.
    TempDir canvas_out;
    const ProcessRun canvas =
        run_process("", std::string(FOVEA_CLIENT_PATH) + " " + server_arg() +
                            " --dataset ch2 --fovea 90,108,90 --layout four-up --size 256 "
                            "--emphasis off --out " + canvas_out.path().string());
    ASSERT_EQ(canvas.code, 0) << canvas.err;
    const client::Image written = client::read_image(canvas_out / "final.png");
    ASSERT_EQ(written.width, 256);
    ASSERT_EQ(written.height, 256);
    EXPECT_EQ(pane_difference(a, written, PaneFit(0, 0, 256, 256, 256, 256, false)), 0)
        << "fovea-client --layout four-up is the window's canvas";
    const client::Image volume = client::read_image(out / "final.png");
    EXPECT_EQ(pane_difference(a, volume, PaneFit(128, 0, 128, 128, volume.width, volume.height, false)), 0)
        << "the 3-D pane is fovea-client's picture at 128";
    const client::Image slice_axial = client::read_image(out / "slice_axial_final.png");
    const client::Image slice_sagittal = client::read_image(out / "slice_sagittal_final.png");
    const client::Image slice_coronal = client::read_image(out / "slice_coronal_final.png");
    EXPECT_EQ(pane_difference(a, slice_axial, axial), 0);
    EXPECT_EQ(pane_difference(a, slice_sagittal,
                              PaneFit(0, 128, 128, 128, slice_sagittal.width,
                                      slice_sagittal.height, true)),
              0);
    EXPECT_EQ(pane_difference(a, slice_coronal,
                              PaneFit(128, 128, 128, 128, slice_coronal.width,
                                      slice_coronal.height, true)),
              0);

    // The click: pixel (c, r) of the axial slice is x = 180 − c (screen left is +x, the
    // patient's right), y = 216 − r (anterior up), z the fovea's.
    const int c = axial.source(click_x, axial.x, 181), row = axial.source(click_y, axial.y, 217);
    const common::Position3 expected{180 - c, 216 - row, 90};
    EXPECT_GT(expected[0], 90) << "left of centre is the patient's right";
    EXPECT_GT(expected[1], 108) << "above centre is anterior";
    const std::regex fovea_line(R"(^fovea (\d+),(\d+),(\d+)$)");
    std::vector<common::Position3> foveas;
    for (const std::string& line : lines_of(r.out)) {
        std::smatch m;
        if (std::regex_match(line, m, fovea_line))
            foveas.push_back({std::stoll(m[1]), std::stoll(m[2]), std::stoll(m[3])});
    }
    ASSERT_GE(foveas.size(), 4u) << "the start, the click, the wheel, the drag\n" << r.out;
    EXPECT_EQ(foveas[1], expected) << r.out;
    EXPECT_EQ(foveas[2], (common::Position3{expected[0], expected[1] + 1, expected[2]}))
        << "a wheel notch over the coronal slice is the next coronal slice (y + 1)";
    // The drag in the axial layout leaves the fovea under its end point; z stays.
    const PaneFit whole(0, 0, 256, 256, 181, 217, true);
    EXPECT_EQ(foveas.back(), (common::Position3{180 - whole.source(200, whole.x, 181),
                                                216 - whole.source(180, whole.y, 217), 90}))
        << r.out;

    // L: the axial layout, the slice through the new fovea (still z = 90) filling the canvas.
    const client::Image b = client::read_image(tmp / "b.png");
    ASSERT_EQ(b.width, 256);
    EXPECT_EQ(pane_difference(b, slice_axial, PaneFit(0, 0, 256, 256, 181, 217, true)), 0);
}

// A screenshot never stops the window: at 1 Mbit/s, where messages keep coming and the render
// thread is never idle, a screenshot asked for right after a click waits — drawing UI frames —
// for the picture that holds the click's fovea and what had arrived, then is written; the
// script goes on after it.
TEST_F(FoveaView, AScreenshotOnASlowLinkWaitsWithoutBlockingTheWindow) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    TempDir tmp;
    std::ofstream(tmp / "script") << "wait 1500\n"
                                  << "click 128 128\n"
                                  << "screenshot " << (tmp / "a.png").string() << "\n"
                                  << "quit\n";
    const ProcessRun r = run_view("--dataset ch2 --size 256 --bandwidth 1M --no-panel --layout four-up",
                                  tmp / "script");
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    const auto lines = lines_of(r.out);
    const std::size_t asked = find_line(lines, " ms] screenshot ");
    const std::size_t written = find_line(lines, "screenshot " + (tmp / "a.png").string() + " after");
    const std::size_t quit = find_line(lines, " ms] quit");
    ASSERT_LT(asked, lines.size()) << r.out;
    ASSERT_LT(written, lines.size()) << r.out;
    ASSERT_LT(quit, lines.size()) << r.out;
    EXPECT_LT(asked, written);
    EXPECT_LT(written, quit) << "the script waits for the screenshot";
    // The click (in the coronal pane at the canvas centre) moved the fovea before the picture
    // was taken.
    std::size_t moved = lines.size();
    for (std::size_t i = asked; i < written; ++i)
        if (lines[i].rfind("fovea ", 0) == 0) moved = i;
    EXPECT_LT(moved, written) << r.out;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(lines[written], m, std::regex("after ([0-9]+) UI frames")));
    EXPECT_GE(std::stoi(m[1]), 1) << "the window kept drawing while it waited";
    EXPECT_TRUE(fs::exists(tmp / "a.png"));
}

// One dialect: the window takes fovea-client's picture flags, and its E key is what
// `--emphasis on` means, so what the window shows fovea-client writes with the same words.
TEST_F(FoveaView, ThePictureFlagsAndTheEKeyMeanWhatFoveaClientsDo) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    TempDir tmp;
    std::ofstream(tmp / "script") << "wait done\nkey E\nscreenshot " << (tmp / "a.png").string()
                                  << "\nquit\n";
    const std::string flags = " --background 0.2,0.1,0.3 --post-filter --size 128";
    const ProcessRun r =
        run_view("--dataset ch2 --fovea 60,120,90 --no-panel" + flags, tmp / "script");
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    TempDir out;
    const ProcessRun headless =
        run_process("", std::string(FOVEA_CLIENT_PATH) + " " + server_arg() +
                            " --dataset ch2 --fovea 60,120,90 --emphasis on" + flags + " --out " +
                            out.path().string());
    ASSERT_EQ(headless.code, 0) << headless.err;
    const client::Image a = client::read_image(tmp / "a.png");
    EXPECT_LE(worst_difference(a, client::read_image(out / "final.png")), 1);
    // And not trivially: without the emphasis the picture differs.
    TempDir plain;
    ASSERT_EQ(run_process("", std::string(FOVEA_CLIENT_PATH) + " " + server_arg() +
                                  " --dataset ch2 --fovea 60,120,90" + flags + " --out " +
                                  plain.path().string())
                  .code,
              0);
    EXPECT_TRUE(pictures_differ(a, client::read_image(plain / "final.png")));
}

// --fovea-mm: the world position becomes the voxel it falls in, through the data set's
// affine; with --fovea too it is a usage error.
TEST_F(FoveaView, FoveaMmIsConvertedWithTheAffine) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    const common::Volume ch2 = common::load_volume(require_dataset("ch2.nii.gz").string());
    const common::Vec3 mm = ch2.affine().apply({70, 120, 95});
    char text[128];
    std::snprintf(text, sizeof text, "%.17g,%.17g,%.17g", mm[0], mm[1], mm[2]);
    TempDir tmp;
    std::ofstream(tmp / "script") << "wait 500\nquit\n";
    const std::string env = "DISPLAY=" + s_xvfb->display() + " LIBGL_ALWAYS_SOFTWARE=1";
    const std::string view = std::string(FOVEA_VIEW_PATH) + " " + server_arg() +
                             " --dataset ch2 --no-panel --size 64 --script " +
                             (tmp / "script").string();
    const ProcessRun r = run_process(env, view + " --fovea-mm " + text);
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    const auto lines = lines_of(r.out);
    std::string last;
    for (const auto& line : lines)
        if (line.rfind("fovea ", 0) == 0) last = line;
    EXPECT_EQ(last, "fovea 70,120,95") << r.out;

    const ProcessRun both = run_process(env, view + " --fovea 1,2,3 --fovea-mm " + text);
    EXPECT_EQ(both.code, 2) << both.out << both.err;
    const ProcessRun outside = run_process(env, view + " --fovea-mm 1000,0,0");
    EXPECT_EQ(outside.code, 2) << outside.out << outside.err;
    EXPECT_NE(outside.err.find("--fovea-mm"), std::string::npos) << outside.err;
}

// A bad transfer function is refused before connecting (nothing listens on port 1, so a
// connection attempt would be the message instead), by both front ends, without a crash.
TEST_F(FoveaView, BadTransferFunctionsAreRefusedBeforeConnecting) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    TempDir tmp;
    std::ofstream(tmp / "broken.json") << "[{\"Name\": \"x\", \"RGBPoints\": [0, 1";
    std::ofstream(tmp / "alpha.json")
        << R"([{"Name":"x","RGBPoints":[0,1,0,0,1,0,1,0],"Points":[0,2,0.5,0]}])";
    const std::string env = "DISPLAY=" + s_xvfb->display() + " LIBGL_ALWAYS_SOFTWARE=1";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"viridis", "'viridis' is neither a preset"},
        {(tmp / "missing.json").string(), "missing.json: cannot open"},
        {(tmp / "broken.json").string(), "broken.json: is not valid JSON"},
        {(tmp / "alpha.json").string(), "alpha = 2 is outside [0, 1]"},
    };
    for (const auto& [tf, message] : cases) {
        for (const std::string program : {FOVEA_VIEW_PATH, FOVEA_CLIENT_PATH}) {
            const ProcessRun r = run_process(env, program +
                                                      " --server 127.0.0.1:1 --dataset ch2 "
                                                      "--fovea 1,2,3 --size 64 --tf " +
                                                      tf);
            EXPECT_TRUE(r.code == 1 || r.code == 2) << program << " --tf " << tf << ": " << r.code;
            EXPECT_NE(r.err.find(message), std::string::npos) << program << ": " << r.err;
            EXPECT_EQ(r.err.find("connect"), std::string::npos) << program << ": " << r.err;
        }
    }
}

// A stream the player cannot apply (a node before its parent, from a fake server written from
// PROTOCOL.md) ends fovea-view with the reason and exit 1 — no crash, no flood of follow-on
// errors, no window left open.
TEST_F(FoveaView, AStreamItCannotApplyEndsItWithTheReason) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    FakeServer server({small_volume_opened(), one_node_batch({1, {0, 0, 0}})});
    TempDir tmp;
    std::ofstream(tmp / "script") << "wait 20000\nquit\n";
    const ProcessRun r = run_process(
        "DISPLAY=" + s_xvfb->display() + " LIBGL_ALWAYS_SOFTWARE=1",
        std::string(FOVEA_VIEW_PATH) + " --server 127.0.0.1:" + std::to_string(server.port()) +
            " --dataset x --fovea 1,1,1 --size 64 --no-panel --script " +
            (tmp / "script").string());
    // Exit 1, not the script's quit (0): it stopped on the error.
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.err.find("the stream cannot be applied"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("its parent has not arrived"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line:\n" << r.err;
}

TEST_F(FoveaView, WithoutADisplayNamesTheWaysOut) {
    const ProcessRun r =
        run_process("env -u DISPLAY -u WAYLAND_DISPLAY",
                    std::string(FOVEA_VIEW_PATH) + " " + server_arg() + " --dataset ch2");
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("fovea-client"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("xvfb-run"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line:\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST_F(FoveaView, TakesTheClientsSecurityFlags) {
    ASSERT_TRUE(s_xvfb->running()) << "Xvfb could not start (Debian package xvfb)";
    const std::string env = "DISPLAY=" + s_xvfb->display() + " LIBGL_ALWAYS_SOFTWARE=1";
    TempDir tmp;
    std::ofstream(tmp / "token") << "t0ken\r\n";
    std::ofstream(tmp / "empty");
    const std::string view = std::string(FOVEA_VIEW_PATH) + " ";
    for (const std::string map : {"", "map --fovea 0,0 "}) {
        // A token over plain TCP and an empty token file are refused before any window.
        const ProcessRun plain =
            run_process(env, view + map + server_arg() + " --dataset ch2 --token-file " +
                                 (tmp / "token").string());
        EXPECT_EQ(plain.code, 2) << map;
        EXPECT_NE(plain.err.find("--allow-plaintext-token"), std::string::npos) << plain.err;
        const ProcessRun empty =
            run_process(env, view + map + server_arg() + " --dataset ch2 --tls --token-file " +
                                 (tmp / "empty").string());
        EXPECT_EQ(empty.code, 2) << map;
        EXPECT_NE(empty.err.find((tmp / "empty").string()), std::string::npos) << empty.err;
    }
    // --tls reaches the connection: this fixture's server speaks plain TCP.
    const ProcessRun tls = run_process(env, view + server_arg() + " --dataset ch2 --tls");
    EXPECT_EQ(tls.code, 1);
    EXPECT_NE(tls.err.find("TLS handshake with fovea-server at"), std::string::npos) << tls.err;
}

TEST(FoveaViewMap, AClickMovesTheMapFoveaAndPlusChangesTheDistortion) {
    TempDir data, tmp;
    fs::create_symlink(require_dataset("counties-10m.json"), data / "counties-10m.json");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string()});
    Xvfb xvfb;
    ASSERT_TRUE(xvfb.running()) << "Xvfb could not start (Debian package xvfb)";
    std::ofstream(tmp / "script") << "wait 1500\nscreenshot " << (tmp / "a.png").string()
                                  << "\nclick 150 300\nwait 1500\nscreenshot "
                                  << (tmp / "b.png").string() << "\nkey PLUS\nwait 500\n"
                                  << "screenshot " << (tmp / "c.png").string() << "\nquit\n";
    const ProcessRun r = run_process(
        "DISPLAY=" + xvfb.display() + " LIBGL_ALWAYS_SOFTWARE=1",
        std::string(FOVEA_VIEW_PATH) + " map --server 127.0.0.1:" + std::to_string(server.port()) +
            " --dataset counties-10m --fovea -72.6851,41.7637 --layers counties,states --where "
            "id^=09 --extent-km 80 --size 400 --no-panel --script " +
            (tmp / "script").string());
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    // The click, south-west of the centre, moves the fovea south-west, still in Connecticut.
    std::smatch m;
    ASSERT_TRUE(std::regex_search(r.out, m, std::regex(R"(fovea (-?[0-9.]+),(-?[0-9.]+))")))
        << r.out;
    const double lon = std::stod(m[1]), lat = std::stod(m[2]);
    EXPECT_LT(lon, -72.6851);
    EXPECT_LT(lat, 41.7637);
    EXPECT_GT(lon, -73.8);
    EXPECT_GT(lat, 40.9);
    const auto a = client::read_image(tmp / "a.png");
    const auto b = client::read_image(tmp / "b.png");
    const auto c = client::read_image(tmp / "c.png");
    EXPECT_GT(worst_difference(a, b), 0) << "the picture follows the new fovea";
    EXPECT_GT(worst_difference(b, c), 0) << "+ changes d";
    // Dark borders on a white ground: the map is drawn, not a blank window.
    const float darkest = *std::min_element(a.rgb.begin(), a.rgb.end());
    EXPECT_LT(darkest, 0.3f);
}

// The map window has the volume view's panel beside it and the map fovea marked at the
// fisheye's centre; its screenshot is the window read back.
TEST(FoveaViewMap, ThePanelAndTheFoveaMarkerAreInTheWindow) {
    TempDir data, tmp;
    fs::create_symlink(require_dataset("states-10m.json"), data / "states-10m.json");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string()});
    Xvfb xvfb;
    ASSERT_TRUE(xvfb.running()) << "Xvfb could not start (Debian package xvfb)";
    std::ofstream(tmp / "script") << "wait 1500\nscreenshot " << (tmp / "a.png").string()
                                  << "\nquit\n";
    const ProcessRun r = run_process(
        "DISPLAY=" + xvfb.display() + " LIBGL_ALWAYS_SOFTWARE=1",
        std::string(FOVEA_VIEW_PATH) + " map --server 127.0.0.1:" + std::to_string(server.port()) +
            " --dataset states-10m --fovea -72.7,41.7 --extent-km 800 --size 400 --script " +
            (tmp / "script").string());
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    const auto a = client::read_image(tmp / "a.png");
    EXPECT_EQ(a.width, 400 + 320) << "the picture and the panel";
    const auto px = client::to_rgb8(a);
    const auto red_near = [&](int x0, int y0, int x1, int y1) {
        int n = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const std::size_t i = 3 * (std::size_t(y) * a.width + x);
                n += px[i] > 180 && px[i + 1] < 90 && px[i + 2] < 90;
            }
        return n;
    };
    EXPECT_GT(red_near(186, 186, 215, 215), 10) << "the marker at the centre";
    EXPECT_EQ(red_near(0, 0, 150, 150), 0) << "and only there";
    // The panel's dark background with light text right of the picture.
    int light = 0, dark = 0;
    for (int y = 0; y < 200; ++y)
        for (int x = 410; x < 700; ++x) {
            const std::size_t i = 3 * (std::size_t(y) * a.width + x);
            (px[i] > 180 ? light : dark) += px[i] > 180 || px[i] < 60;
        }
    EXPECT_GT(dark, 10 * light);
    EXPECT_GT(light, 100);
}

}  // namespace
}  // namespace fovea::test
