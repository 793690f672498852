#include "client/app/player.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <utility>

#include "client/app/composition.hpp"
#include "client/io/image_io.hpp"
#include "client/io/png_file.hpp"
#include "client/render/annotations.hpp"
#include "client/render/orientation.hpp"
#include "client/render/reference_renderers.hpp"
#include "client/render/thick_ray_renderer.hpp"
#include "common/foveal/fovea.hpp"
#include "common/image/image_codec.hpp"
#include "common/util/errors.hpp"
#include "common/util/process_memory.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::client {

using namespace fovea::common;

namespace {

nlohmann::json view_json(const WorldView& v) {
    return {{"name", v.name},     {"direction", v.direction}, {"up", v.up},
            {"az_deg", v.az_deg}, {"el_deg", v.el_deg},       {"roll_deg", v.roll_deg}};
}

}  // namespace

Player::Player(PlayerOptions options)
    : m_options(std::move(options)),
      m_store(m_options.keep_node_set || m_options.renderer == RendererKind::straightforward) {
    // A bad name or file fails here, before anything streams, not at Opened.
    check_transfer_function_spec(m_options.tf);
    std::filesystem::create_directories(m_options.out_dir);
    // PNG frames are written with libpng; other formats need OpenImageIO, whose libraries
    // take a few hundred milliseconds to load: done while the connection and the first
    // messages are under way, not when the first picture is due. A module that cannot load is
    // reported by that first write.
    if (m_options.write_frames && m_options.format != "png") {
        m_image_module = std::async(std::launch::async, [] {
            try {
                common::image_codec();
            } catch (const std::exception&) {
            }
        });
    }
}

void Player::feed(const Arrival& a) {
    ++m_fed;
    if (!a.sent) m_wire_bytes += a.wire_bytes;
    std::visit(
        [&](const auto& m) {
            using M = std::decay_t<decltype(m)>;
            if constexpr (std::is_same_v<M, proto::Open>) {
                if (a.sent) set_fovea(m.fovea);
            } else if constexpr (std::is_same_v<M, proto::SetFovea>) {
                if (a.sent) {
                    set_fovea(m.fovea);
                    m_changed = m_changed || m_options.render.emphasis.any();
                }
            } else if constexpr (std::is_same_v<M, proto::Opened>) {
                m_store.open(m);
                bake_tf();
                if (m_pending_fovea) set_fovea(*std::exchange(m_pending_fovea, std::nullopt));
            } else if constexpr (std::is_same_v<M, proto::NodeBatch>) {
                if (!m_store.is_open()) throw FormatError("NodeBatch before Opened");
                if (m_store.apply(m) > 0) m_changed = true;
            } else if constexpr (std::is_same_v<M, proto::Done>) {
                m_done = true;
            } else if constexpr (std::is_same_v<M, proto::Error>) {
                if (!a.sent) m_error = m;
            }
        },
        a.message);
}

void Player::set_fovea(const proto::FoveaSpec& spec) {
    if (spec.kind == proto::FoveaKind::world_mm) {
        // The server resolves it the same way (PROTOCOL.md §3.5); before Opened the affine is
        // not known yet.
        if (!m_store.is_open()) {
            m_pending_fovea = spec;
            return;
        }
        const auto& h = m_store.header();
        m_fovea = fovea_from_voxel(voxel_from_world({spec.value[0], spec.value[1], spec.value[2]},
                                                    h.affine, h.layout.dims(), "fovea"));
        return;
    }
    m_fovea = fovea_from_voxel(
        {std::int64_t(spec.value[0]), std::int64_t(spec.value[1]), std::int64_t(spec.value[2])});
}

std::string tf_range_text(const Player& player) {
    const TfRange range = player.tf_range_in_use();
    char text[96];
    std::snprintf(text, sizeof text, "%.6g..%.6g", range.lo, range.hi);
    return std::string(text) + " (" + player.tf_range_origin() + ")";
}

// Whether the default range is the server's display range (else the whole value range).
bool Player::spans_display_range() const {
    if (m_options.tf_default == TfDefaultRange::full) return false;
    if (m_options.tf_default == TfDefaultRange::display) return true;
    // automatic: a preset yes; a ParaView file is rescaled onto the data range, as ParaView does.
    const auto presets = TransferFunction::preset_names();
    return std::find(presets.begin(), presets.end(), m_options.tf) != presets.end();
}

TfRange Player::tf_range_in_use() const {
    FOVEA_CHECK(m_store.is_open());
    const proto::Opened& m = m_store.opened();
    if (m_options.tf_range) return *m_options.tf_range;
    if (m.display && spans_display_range()) return TfRange{m.display->lo, m.display->hi};
    return TfRange{m.value_min, m.value_max};
}

std::string Player::tf_range_origin() const {
    FOVEA_CHECK(m_store.is_open());
    if (m_options.tf_range) return "as asked";
    if (m_store.opened().display && spans_display_range()) return "1-99 % percentiles";
    return "data range";
}

void Player::bake_tf() {
    const proto::Opened& m = m_store.opened();
    const Vec3& s = m.spacing;
    const double unit =
        m_options.opacity_unit > 0 ? m_options.opacity_unit : std::min({s[0], s[1], s[2]});
    const auto tf = TransferFunction::from_spec(m_options.tf, m.value_min, m.value_max, unit,
                                                tf_range_in_use());
    // Labels are integers whatever the data type: one table entry each, never a bin of several.
    m_tf.emplace(tf, m.value_min, m.value_max, m.type != ScalarType::f32 || tf.labels());
    m_changed = true;
}

void Player::set_tf(const std::string& spec) {
    const std::string previous = m_options.tf;
    m_options.tf = spec;
    if (!m_store.is_open()) return;
    try {
        bake_tf();
    } catch (...) {
        // Keep the previous function in force, so a bad spec leaves a working player.
        m_options.tf = previous;
        throw;
    }
}

Image Player::render_now(RenderStats* stats) {
    m_changed = false;
    if (!m_store.is_open()) return Image();
    RenderStats local;
    const auto t0 = std::chrono::steady_clock::now();
    keep(render(local));
    local.render_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (stats) *stats = local;
    return m_last;
}

void Player::keep(Image picture) {
    // The picture it replaces lends its buffer to the next frame (FrameBuffers::spare).
    m_buffers.spare = std::exchange(m_last, std::move(picture));
}

Image Player::render(RenderStats& stats) {
    if (!m_tf) throw FormatError("no transfer function for the stream yet");
    return m_store.visit([&](auto approximation, const auto& nodes, const auto& octree) {
        using C = std::decay_t<decltype(approximation[0])>;
        return render_view<C>(m_store.header(), approximation, nodes, octree, *m_tf,
                              m_options.render, m_options.renderer, m_fovea, &stats, &m_buffers);
    });
}

void Player::write_frame(const std::string& name, std::uint64_t t_us, const char* cut) {
    RenderStats stats;
    const auto t0 = std::chrono::steady_clock::now();
    std::optional<Image> canvas;
    if (m_options.layout != Layout::volume) {
        // The canvas fovea-view shows for this layout; compose renders the 3-D pane (m_last)
        // at its pane's size and leaves the render settings as they were.
        const auto composed =
            compose(*this, m_options.layout, m_options.canvas_side, m_options.render);
        stats = composed->stats;
        canvas = from_rgb8(composed->canvas.width, composed->canvas.height, composed->canvas.rgb);
    } else {
        keep(render(stats));
    }
    const double render_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const std::filesystem::path file = m_options.out_dir / (name + "." + m_options.format);
    if (canvas) {
        write_image(*canvas, file);
    } else if (m_options.annotate) {
        // On a copy: m_last stays the renderer's picture (last_image(), the buffer reuse).
        Image shown = m_last;
        annotate_frame(shown);
        write_image(shown, file);
    } else {
        write_image(m_last, file);
    }
    if (m_options.slices) write_slices(name);
    const auto cells = voxel_count(m_store.header().layout.approximation_dims());
    m_log.push_back({{"file", name + "." + m_options.format},
                     {"t_ms", double(t_us) / 1000.0},
                     {"cut", cut},
                     {"bytes_wire", m_wire_bytes},
                     {"bytes_coefficients", 4 * (std::uint64_t(cells) + 7 * m_store.node_count())},
                     {"nodes", m_store.node_count()},
                     {"rate", m_store.complete_rate()},
                     {"render_ms", render_ms},
                     {"visits", stats.visits},
                     {"renderer", to_string(m_options.renderer)},
                     {"view", view_json(m_options.render.view)},
                     {"oblique", stats.oblique},
                     {"rays", stats.rays},
                     {"splits", stats.splits},
                     {"warp_pixels", stats.warp_pixels},
                     {"octree_bytes", m_store.octree_bytes()}});
    // After the picture is written, so its buffers count too: what the process holds then.
    if (const auto memory = read_process_memory()) {
        m_log.back()["memory"] = {{"rss_bytes", memory->rss_bytes},
                                  {"pss_bytes", memory->pss_bytes},
                                  {"private_bytes", memory->private_bytes},
                                  {"anonymous_bytes", memory->anonymous_bytes}};
    }
    m_changed = false;
    m_shown_rate = m_store.complete_rate();
}

void Player::write_turntable(std::uint64_t t_us) {
    const int n = m_options.turntable;
    if (n <= 0) return;
    const WorldView start = m_options.render.view;
    for (int k = 0; k < n; ++k) {
        // The eye circles the volume's centre about the view's up axis.
        m_options.render.view = turned(start, 2 * std::numbers::pi * k / n);
        char name[32];
        std::snprintf(name, sizeof name, "turn_%03d", k);
        write_frame(name, t_us, "turntable");
    }
    m_options.render.view = start;
}

void Player::frame(std::uint64_t t_us, FrameCut cut) {
    if (!m_store.is_open() || !m_options.write_frames) {
        m_changed = false;
        m_shown_rate = m_store.is_open() ? m_store.complete_rate() : 0;
        return;
    }
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05zu", ++m_frames);
    write_frame(name, t_us, cut == FrameCut::rate ? "rate" : "tick");
}

void Player::annotate_frame(Image& image) const {
    const WaveletHeader& h = m_store.header();
    const proto::Opened& opened = m_store.opened();
    const Camera camera = make_camera(h, m_options.render);
    Annotations a;
    a.colour_bar = Annotations::ColourBar{
        baked_tf(), tf_range_in_use(),
        m_options.window, m_options.level};
    a.pixel_mm = camera.pixel_mm_x();
    a.letters = edge_letters(m_options.render.view);
    // Where the window puts its crosshair too: the fovea's γ projected by the camera.
    const Vec3 at = camera.project({m_fovea[0], m_fovea[1], m_fovea[2]});
    a.crosshair = std::array<double, 2>{at[0], at[1]};
    a.text = stream_figures_text(m_store.complete_rate(), m_store.node_count(), opened.total_nodes,
                                 m_wire_bytes, m_store.octree_bytes(), m_done);
    annotate(image, a);
}

HeldSlice Player::slice_now(SlicePlane plane) const {
    FOVEA_CHECK(m_store.is_open());
    const WaveletHeader& h = m_store.header();
    const TfRange range = tf_range_in_use();
    const Position3 through{static_cast<std::int64_t>(std::floor(m_fovea[0])),
                            static_cast<std::int64_t>(std::floor(m_fovea[1])),
                            static_cast<std::int64_t>(std::floor(m_fovea[2]))};
    HeldSlice held;
    held.sampling = slice_sampling(h.layout.dims(), h.spacing, h.affine, plane,
                                   m_options.slice_convention, through);
    held.image = m_store.visit([&](auto, const auto&, const auto& octree) {
        return render_slice(octree, held.sampling, range);
    });
    return held;
}

void Player::write_slices(const std::string& name) {
    // frame_00001 → slice_axial_00001; final → slice_axial_final.
    const std::string suffix = name.rfind("frame_", 0) == 0 ? name.substr(6) : name;
    for (const SlicePlane plane : {SlicePlane::axial, SlicePlane::coronal, SlicePlane::sagittal}) {
        const HeldSlice held = slice_now(plane);
        const SliceImage& slice = held.image;
        std::vector<std::uint8_t> rgb(3 * slice.gray.size());
        if (m_options.annotate) {
            // Through a float picture, whose 8-bit rounding gives each gray level back.
            Image picture(slice.width, slice.height);
            for (std::size_t i = 0; i < slice.gray.size(); ++i) {
                picture.rgb[3 * i] = picture.rgb[3 * i + 1] = picture.rgb[3 * i + 2] =
                    float(slice.gray[i]) / 255.f;
            }
            Annotations a;
            a.pixel_mm = held.sampling.pixel_mm(m_store.header().spacing);
            a.letters = edge_letters(held.sampling.axes, m_store.header().affine);
            // The fovea is a voxel's centre: where the slice shows that voxel.
            a.crosshair =
                held.sampling.pixel_of({static_cast<std::int64_t>(std::floor(m_fovea[0])),
                                        static_cast<std::int64_t>(std::floor(m_fovea[1])),
                                        static_cast<std::int64_t>(std::floor(m_fovea[2]))});
            annotate(picture, a);
            rgb = to_rgb8(picture);
        } else {
            for (std::size_t i = 0; i < slice.gray.size(); ++i) {
                rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = slice.gray[i];
            }
        }
        write_png_rgb8(m_options.out_dir / ("slice_" + to_string(plane) + "_" + suffix + ".png"),
                       slice.width, slice.height, rgb);
    }
}

void Player::finish(std::uint64_t t_us) {
    if (m_store.is_open()) {
        write_frame("final", t_us, "final");
        write_turntable(t_us);
        if (!m_options.save_volume.empty()) {
            write_volume(m_store.foveated_volume(), m_options.save_volume);
        }
    }
    std::ofstream out(m_options.out_dir / "frames.json");
    out << m_log.dump(2) << "\n";
    if (!out) throw FormatError((m_options.out_dir / "frames.json").string() + ": cannot write");
}

}  // namespace fovea::client
