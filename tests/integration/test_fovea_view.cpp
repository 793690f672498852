// fovea-view run as a process against a real fovea-server (issue 6), under an Xvfb this test
// starts itself with Mesa's software OpenGL: a scripted session (click to fovea, view and TF
// keys, screenshots equal to what fovea-client renders), and the error without a display.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include "client/io/image_io.hpp"
#include "client/render/view.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/server_process.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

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
    const std::string cmd = env + " timeout 180 " + command + " >" + (tmp / "out").string() +
                            " 2>" + (tmp / "err").string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(tmp / "out"), slurp(tmp / "err")};
}

float max_channel(const client::Image& image) {
    float m = 0;
    for (float v : image.rgb) m = std::max(m, v);
    return m;
}

// The largest 8-bit difference between two images of one size; -1 when the sizes differ.
int worst_difference(const client::Image& a, const client::Image& b) {
    if (a.width != b.width || a.height != b.height) return -1;
    const auto x = client::to_rgb8(a), y = client::to_rgb8(b);
    int worst = 0;
    for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::abs(x[i] - y[i]));
    return worst;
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
                                  << "screenshot " << (tmp / "a.png").string() << "\n"
                                  << "click " << geometry.width() / 2 << " "
                                  << geometry.height() / 2 << "\n"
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
    const ProcessRun r = run_process("DISPLAY=" + s_xvfb->display() + " LIBGL_ALWAYS_SOFTWARE=1",
                                     std::string(FOVEA_VIEW_PATH) + " " + server_arg() +
                                         " --dataset ch2 --no-panel --size 256 --script " +
                                         (tmp / "script").string());
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    // + and B reach the server as the stream's new limits.
    EXPECT_NE(r.out.find("limits stop_rate=1 bandwidth_bps=0"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("limits stop_rate=1 bandwidth_bps=100000000"), std::string::npos);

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
        moved = s_server->log().find("1 fovea moves") != std::string::npos;
        if (!moved) std::this_thread::sleep_for(50ms);
    }
    EXPECT_TRUE(moved) << s_server->log();

    const client::Image b = client::read_image(tmp / "b.png");
    const client::Image c = client::read_image(tmp / "c.png");
    const client::Image d = client::read_image(tmp / "d.png");
    EXPECT_NE(worst_difference(b, c), 0) << "the view key changes the image";
    EXPECT_NE(worst_difference(c, d), 0) << "the TF key changes the image";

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
    const int worst = worst_difference(final_image, b);
    EXPECT_GE(worst, 0) << "sizes differ: " << final_image.width << "x" << final_image.height
                        << " vs " << b.width << "x" << b.height;
    EXPECT_LE(worst, 1) << "8-bit difference from fovea-client's final.png";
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
            "id^=09 --extent-km 80 --size 400 --script " +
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

}  // namespace
}  // namespace fovea::test
