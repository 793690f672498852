#pragma once
// Player: turns a stream of timed messages into frames on disk — the part of the headless
// client that a live run and a replay share, so both make the same pictures from the same
// messages (issue 4).
//
// Frames are cut on a fixed clock: a frame for tick T = k · every shows every message that
// arrived at or before T, and is written only when the picture changed. A live run renders
// tick T once its receiver has caught up with T; a replay renders it when it meets the first
// record after T. The final frame holds everything. With `cut_rates` a live run also cuts a
// frame as soon as it has fed a batch that completes a rate — how many messages that frame
// holds depends on how far the receiver got meanwhile, so the recording keeps each such cut
// (a marker naming the message count) and a replay cuts at the same places.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <future>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "client/app/layout.hpp"
#include "client/render/render_view.hpp"
#include "client/render/slices.hpp"
#include "client/render/transfer_function.hpp"
#include "client/render/view.hpp"
#include "client/store/coefficient_store.hpp"
#include "proto/wire.hpp"

namespace fovea::client {

/// The range a transfer function spans when neither --window/--level nor --tf-range LO,HI
/// names one.
enum class TfDefaultRange {
    /// A preset: the server's display range (the data's 1st–99th percentiles, protocol version
    /// 3) when it sent one, else the whole value range. A ParaView file: the whole value range,
    /// as ParaView's "rescale to data range" lays it.
    automatic,
    full,     ///< the whole [value_min, value_max] (`--tf-range full`)
    display,  ///< the display range, for a ParaView file too (`--tf-range display`)
};

struct PlayerOptions {
    std::filesystem::path out_dir = "out";
    std::string format = "png";  ///< "png" or "exr"
    RenderSettings render;
    RendererKind renderer = RendererKind::thick;
    std::string tf = "mri-brain";     ///< preset name or ParaView JSON file
    std::optional<TfRange> tf_range;  ///< --window/--level or --tf-range; none: tf_default
    TfDefaultRange tf_default = TfDefaultRange::automatic;
    double opacity_unit = 0;            ///< 0: the smallest voxel spacing
    std::filesystem::path save_volume;  ///< empty: none
    std::chrono::milliseconds every{100};
    bool write_frames = true;  ///< false: only final.png (and frames.json)
    int turntable = 0;         ///< > 0: finish() also writes this many turn_NNN pictures
    /// `--layout`: every picture is that layout's canvas of canvas_side² pixels (composition.hpp),
    /// as fovea-view shows it; Layout::volume: the 3-D picture alone.
    Layout layout = Layout::volume;
    int canvas_side = 512;
    /// Each frame also writes the axial, coronal and sagittal slices through the fovea
    /// (slice_axial_00001.png …, slice_axial_final.png), gray over the TF's range.
    bool slices = false;
    SliceConvention slice_convention = SliceConvention::radiological;
    /// `--annotate`: every picture written (frames, turntable, slices) gets the context of
    /// annotations.hpp drawn over it; off, the files are the renderers' pictures as they are.
    bool annotate = false;
    /// `--window/--level` as given, for the colour bar's label (tf_range holds their span).
    std::optional<double> window, level;
    /// Keep the node set beside the octree, so the straightforward renderer can be chosen later
    /// (it is kept anyway when `renderer` is straightforward).
    bool keep_node_set = false;
    /// Live runs: also cut a frame as soon as a rate completes (`--cut rates`), not only on
    /// the ticks. Replays follow the cuts their recording holds whatever this says.
    bool cut_rates = false;
};

/// A slice through the fovea as the held coefficients show it, and where its pixels sample.
struct HeldSlice {
    SliceSampling sampling;
    SliceImage image;
};

/// Why a frame was cut, as frames.json's "cut" names it.
enum class FrameCut { tick, rate };

/// One timed message: received from the server, or sent by the client (Open, SetFovea).
struct Arrival {
    std::uint64_t t_us = 0;  ///< since connect
    bool sent = false;
    proto::Message message;
    std::size_t wire_bytes = 0;  ///< the frame's size on the wire
};

/// Thread safety: none; the rendering thread owns it.
class Player {
  public:
    explicit Player(PlayerOptions options);

    /// Applies one message. Throws common::FormatError for a malformed batch or header.
    void feed(const Arrival& arrival);
    /// True once something changed the picture since the last frame.
    bool changed() const { return m_changed; }
    bool is_open() const { return m_store.is_open(); }
    /// Renders the held volume and writes frame_NNNNN.<format>, with its frames.json entry;
    /// `t_us` is the tick, or the moment a rate cut was made.
    void frame(std::uint64_t t_us, FrameCut cut = FrameCut::tick);
    /// Messages fed so far (a recording's frame records, counted from 1, are fed one each).
    std::uint64_t fed() const { return m_fed; }
    /// True once the stream's complete rate has grown since the last frame was drawn.
    bool rate_completed() const {
        return m_store.is_open() && m_store.complete_rate() > m_shown_rate;
    }
    /// Writes final.<format> (when the stream opened), frames.json and the saved volume.
    void finish(std::uint64_t t_us);

    const CoefficientStore& store() const { return m_store; }
    std::size_t frames_written() const { return m_frames; }
    std::uint64_t wire_bytes() const { return m_wire_bytes; }
    /// The server's Error, if one arrived.
    const std::optional<proto::Error>& server_error() const { return m_error; }
    bool done() const { return m_done; }
    /// The last image rendered.
    const Image& last_image() const { return m_last; }

    /// Renders the held volume without writing a file (an empty image before Opened); clears
    /// changed(). `stats`, when given, receives the work counters and the time taken.
    Image render_now(RenderStats* stats = nullptr);
    /// The options in force; render settings and the renderer may be changed between renders
    /// (a changed TF spec needs set_tf).
    PlayerOptions& options() { return m_options; }
    const PlayerOptions& options() const { return m_options; }
    /// Switches the transfer function (preset name or ParaView JSON file) and rebakes it over
    /// the stream's value range once open. Throws common::UsageError for an unknown spec.
    void set_tf(const std::string& spec);
    /// The data values the transfer function and the slices' gray span: --window/--level or
    /// --tf-range LO,HI, else as options().tf_default says (the server's display range for a
    /// preset, when it sent one; else the data's whole range). Only once open.
    TfRange tf_range_in_use() const;
    /// Where tf_range_in_use() comes from: "as asked", "1-99 % percentiles" (the server's
    /// display range) or "data range". Only once open.
    std::string tf_range_origin() const;
    /// The baked transfer function; null before Opened.
    const BakedTransferFunction* baked_tf() const { return m_tf ? &*m_tf : nullptr; }
    /// The slice of `plane` through the fovea (the convention in options()), from the octree,
    /// gray over tf_range_in_use(). Only once open.
    HeldSlice slice_now(SlicePlane plane) const;
    /// The fovea the client last sent, in voxel coordinates (γ).
    const common::FoveaPoint<3>& fovea() const { return m_fovea; }

  private:
    Image render(RenderStats& stats);
    void keep(Image picture);
    void write_frame(const std::string& name, std::uint64_t t_us, const char* cut);
    void write_turntable(std::uint64_t t_us);
    void write_slices(const std::string& name);
    /// Draws the annotations of the current view, fovea and stream figures onto `image`.
    void annotate_frame(Image& image) const;
    void bake_tf();
    bool spans_display_range() const;

    PlayerOptions m_options;
    CoefficientStore m_store;
    /// The image module loading in the background while the stream starts (see Player()).
    std::future<void> m_image_module;
    std::optional<BakedTransferFunction> m_tf;
    FrameBuffers m_buffers;
    void set_fovea(const proto::FoveaSpec& spec);

    common::FoveaPoint<3> m_fovea{0.5, 0.5, 0.5};
    std::optional<proto::FoveaSpec> m_pending_fovea;  ///< a world-mm fovea sent before Opened
    bool m_changed = false;
    bool m_done = false;
    std::optional<proto::Error> m_error;
    std::size_t m_frames = 0;
    std::uint64_t m_fed = 0;
    std::uint32_t m_shown_rate = 0;  ///< the complete rate when the last frame was drawn
    std::uint64_t m_wire_bytes = 0;
    nlohmann::json m_log = nlohmann::json::array();
    Image m_last;
};

/// "LO..HI (where from)": the player's tf_range_in_use and tf_range_origin, 6 significant
/// digits, for panels and logs.
std::string tf_range_text(const Player& player);

}  // namespace fovea::client
