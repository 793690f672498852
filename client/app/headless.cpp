#include "client/app/headless.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>
#include <thread>
#include <type_traits>

#include "client/app/access_options.hpp"
#include "client/app/map_command.hpp"
#include "client/app/map_options.hpp"
#include "client/app/opening_fovea.hpp"
#include "client/app/picture_options.hpp"
#include "client/app/player.hpp"
#include "client/app/tf_range_options.hpp"
#include "client/app/volume_options.hpp"
#include "client/io/recording_file.hpp"
#include "client/net/connection.hpp"
#include "common/foveal/fovea.hpp"
#include "common/util/bandwidth.hpp"
#include "common/util/command_line.hpp"
#include "common/util/errors.hpp"
#include "proto/recording.hpp"

namespace fovea::client {

using namespace fovea::common;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

std::uint64_t micros_since(Clock::time_point t0) {
    return static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0).count());
}

std::uint64_t unix_micros() {
    return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                          std::chrono::system_clock::now().time_since_epoch())
                                          .count());
}

struct Until {
    enum Kind { done, rate, bytes } kind = done;
    double value = 0;
};

Until parse_until(const std::string& text) {
    if (text == "done") return {};
    const auto eq = text.find('=');
    const std::string key = text.substr(0, eq);
    double v = -1;
    if (eq != std::string::npos) {
        try {
            std::size_t used = 0;
            v = std::stod(text.substr(eq + 1), &used);
            if (used != text.size() - eq - 1) v = -1;
        } catch (const std::exception&) {
        }
    }
    if (key == "rate" && v > 0) return {Until::rate, v};
    if (key == "bytes" && v > 0) return {Until::bytes, v};
    throw UsageError("--until '" + text + "': expected done, rate=R (> 0) or bytes=B (> 0)");
}

// What the receiving thread and the rendering thread share.
struct Channel {
    std::mutex mutex;
    std::condition_variable cv;
    std::deque<Arrival> arrivals;
    std::deque<proto::Message> to_send;  // sent by the receiving thread, which owns the socket
    std::uint64_t caught_up_us = 0;      // every frame received from now on arrives later
    // The receiver is waiting for bytes with nothing received and not yet timestamped: a
    // frame it returns now gets a time after now, so the render thread need not wait for it.
    bool receiving = false;
    // Batches so far whose complete rate passed the one before them (for --cut rates).
    std::uint64_t rate_completions = 0;
    std::uint32_t batch_rate = 0;
    bool ended = false;
    bool stop = false;    // the main thread gave up on the stream (data it cannot apply)
    std::string failure;  // why the stream ended early ("" for a normal end)
};

// Receives frames until Done, an Error, the byte limit or a broken connection; records them.
// A frame is recorded before the render thread can see it, under the channel's lock, so a
// cut marker the render thread writes there comes after every record its frame holds.
void receive_loop(Connection& connection, Channel& ch, Clock::time_point t0,
                  RecordingFile* recording, const Until& until, std::uint64_t bytes_so_far) {
    std::vector<std::uint8_t> raw;
    std::uint64_t wire = bytes_so_far;
    try {
        while (true) {
            std::deque<proto::Message> sends;
            {
                std::lock_guard lock(ch.mutex);
                if (ch.stop) {
                    ch.ended = true;
                    break;
                }
                sends.swap(ch.to_send);
                // Back from a read that timed out: the sends below get times of their own.
                if (!sends.empty()) ch.receiving = false;
            }
            for (const auto& m : sends) {
                connection.send(m);
                std::vector<std::uint8_t> frame;
                if (recording) proto::append_message(frame, m);
                std::lock_guard lock(ch.mutex);
                const std::uint64_t t = micros_since(t0);
                if (recording) recording->append(t, true, frame);
                ch.caught_up_us = t;
                ch.arrivals.push_back({t, true, m, 0});
            }
            {
                std::lock_guard lock(ch.mutex);
                ch.receiving = true;
            }
            ch.cv.notify_all();
            proto::Message message;
            try {
                message = connection.receive(50ms, &raw);
            } catch (const NetError& e) {
                if (e.timed_out()) continue;
                std::lock_guard lock(ch.mutex);
                ch.receiving = false;
                throw;
            }
            wire += raw.size();
            const bool is_done = std::holds_alternative<proto::Done>(message);
            const auto* error = std::get_if<proto::Error>(&message);
            std::string failure;
            if (error) failure = "the server ended the stream: " + error->sentence;
            const auto* batch = std::get_if<proto::NodeBatch>(&message);
            {
                // Timestamped under the lock: a render thread that saw `receiving` at time T
                // held it, so this frame's time is after T.
                std::lock_guard lock(ch.mutex);
                const std::uint64_t t = micros_since(t0);
                if (recording) recording->append(t, false, raw);
                ch.receiving = false;
                ch.caught_up_us = t;
                if (batch && batch->complete_rate > ch.batch_rate) {
                    ch.batch_rate = batch->complete_rate;
                    ++ch.rate_completions;
                }
                ch.arrivals.push_back({t, false, std::move(message), raw.size()});
            }
            ch.cv.notify_all();
            if (is_done || error || (until.kind == Until::bytes && double(wire) >= until.value)) {
                if (!is_done && !error) connection.send(proto::Close{});
                std::lock_guard lock(ch.mutex);
                ch.ended = true;
                ch.failure = failure;
                break;
            }
        }
    } catch (const std::exception& e) {
        std::lock_guard lock(ch.mutex);
        ch.ended = true;
        ch.failure = e.what();
    }
    ch.cv.notify_all();
}

struct CommonOptions {
    PlayerOptions player;
    std::string view = "+x";
    std::string every = "100ms";
    PictureArgs picture;  // --background, --emphasis, --post-filter, as fovea-view takes them
    std::string renderer = "thick";
    std::string cut = "ticks";
    double oblique_levels = 16;  // 8-bit levels
    int threads = 0;
    TfRangeArgs tf_range;
    bool neurological = false;
    std::string layout = "3d";
};

PlayerOptions resolve(CommonOptions& o) {
    PlayerOptions p = o.player;
    p.render.view = parse_world_view(o.view);
    o.picture.apply(p.render);
    p.render.oblique_tolerance = o.oblique_levels / 255.0;
    p.render.threads = o.threads;
    p.renderer = parse_renderer(o.renderer);
    p.every = cli::parse_duration(o.every, "--every");
    if (p.every.count() <= 0) throw UsageError("--every '" + o.every + "': must be longer than 0");
    if (o.cut != "ticks" && o.cut != "rates") {
        throw UsageError("--cut '" + o.cut + "': expected ticks or rates");
    }
    p.cut_rates = o.cut == "rates";
    if (p.format != "png" && p.format != "exr") {
        throw UsageError("--format '" + p.format + "': expected png or exr");
    }
    if (p.render.size < 0 || p.render.size > 16384)
        throw UsageError("--size must be 0..16384 (0: one pixel per smallest voxel spacing)");
    p.tf = o.tf_range.tf_spec(p.tf);     // --labels
    check_transfer_function_spec(p.tf);  // before connecting, like every other option
    p.tf_range = o.tf_range.resolve();
    p.tf_default = o.tf_range.default_range();
    p.window = o.tf_range.window;
    p.level = o.tf_range.level;
    p.slice_convention =
        o.neurological ? SliceConvention::neurological : SliceConvention::radiological;
    p.layout = parse_layout_option(o.layout);
    if (p.layout != Layout::volume) {
        // fovea-view's canvas: the --size square (512 when none is given).
        if (p.render.size > 0) p.canvas_side = p.render.size;
        // The context drawn on a picture is drawn for the 3-D picture's pixels and mm;
        // fovea-view draws its panes' own.
        if (p.annotate) {
            throw UsageError("--annotate draws on the 3-D picture; with --layout " + o.layout +
                             " it is not available (use --layout 3d)");
        }
    }
    return p;
}

int list_datasets(const std::string& server, const Access& access, std::ostream& out) {
    const auto [host, port] = parse_host_port(server);
    auto c = Connection::connect(host, port, 5s, access.tls);
    say_hello(*c, "fovea-client", access.token);
    c->send(proto::ListDatasets{});
    for (const auto& d : expect_message<proto::DatasetList>(*c, 10s).datasets) {
        if (d.kind == proto::DatasetKind::map) {
            out << d.name << "  map  " << d.map.features << " features, " << int(d.map.zooms)
                << " zooms, finest tiles " << d.map.finest_tile_deg
                << "°  (fovea-client map --dataset " << d.name << " --fovea LON,LAT)\n";
            continue;
        }
        out << d.name << "  volume  " << d.dims[0] << "x" << d.dims[1] << "x" << d.dims[2] << "  "
            << to_string(d.type) << "  spacing " << d.spacing[0] << "," << d.spacing[1] << ","
            << d.spacing[2] << " mm  L=" << int(d.levels) << "  range " << d.value_min << ".."
            << d.value_max;
        // The range a preset spans by default (an older server sends none).
        if (d.display) out << "  display " << d.display->lo << ".." << d.display->hi;
        out << "\n";
    }
    c->send(proto::Close{});
    return 0;
}

int replay(const std::string& file, PlayerOptions options, std::ostream& out, std::ostream& err) {
    const std::vector<std::uint8_t> bytes = read_recording_file(file);
    proto::RecordingReader reader(bytes);
    if (reader.status() != proto::DecodeStatus::ok) {
        throw FormatError(file + ": not a fovea recording (" + proto::to_string(reader.status()) +
                          ")");
    }
    // Where the live run cut frames besides its ticks: the markers come after the records
    // they count, so they are gathered first. A damaged record stops this scan and the replay
    // below at the same place.
    std::vector<proto::RecordedFrame> cuts;
    {
        proto::RecordingReader scan(bytes);
        proto::RecordedFrame record;
        while (scan.next(record)) {
            if (record.kind == proto::RecordKind::cut) cuts.push_back(std::move(record));
        }
    }
    const auto every_us = static_cast<std::uint64_t>(options.every.count()) * 1000;
    Player player(std::move(options));
    std::uint64_t tick = every_us, last_t = 0;
    std::size_t next_cut = 0;
    std::uint16_t version = proto::protocol_version;
    proto::RecordedFrame record;
    while (reader.next(record)) {
        if (record.kind != proto::RecordKind::frame) continue;
        const bool sent = record.arrival_us & recording_sent_flag;
        const std::uint64_t t = record.arrival_us & ~recording_sent_flag;
        while (t > tick) {
            if (player.changed()) player.frame(tick);
            tick += every_us;
        }
        proto::Message message;
        std::string why;
        if (proto::decode_message(record.frame, message, &why, version) !=
            proto::DecodeStatus::ok) {
            throw FormatError(file + ": record at byte " + std::to_string(reader.offset()) + ": " +
                              why);
        }
        // A recording of a version-1/2 session reads in that version's layouts.
        if (const auto* welcome = std::get_if<proto::Welcome>(&message)) {
            if (!proto::speaks_version(welcome->version)) {
                throw FormatError(file + ": record at byte " + std::to_string(reader.offset()) +
                                  ": " + proto::welcome_refusal(welcome->version));
            }
            version = welcome->version;
        }
        player.feed(
            {t, sent, std::move(message), proto::frame_header_bytes + record.frame.payload.size()});
        last_t = t;
        if (next_cut < cuts.size() && cuts[next_cut].cut_frame_records == player.fed()) {
            if (player.changed()) player.frame(cuts[next_cut].arrival_us, FrameCut::rate);
            ++next_cut;
        }
    }
    player.finish(last_t);
    out << "replayed " << file << ": " << player.store().node_count() << " nodes, "
        << player.frames_written() << " frames\n";
    if (!reader.stop_reason().empty()) {
        err << "fovea-client: " << file << ": " << reader.stop_reason()
            << "; rendered what it holds\n";
        return 1;
    }
    return 0;
}

/// What the stream has brought so far, on one line of stderr that rewrites itself on a
/// terminal (one line per update elsewhere), at most every 250 ms.
class ProgressLine {
  public:
    ProgressLine(bool on, std::ostream& err) : m_on(on), m_tty(isatty(STDERR_FILENO)), m_err(err) {}

    void update(const Player& player, Clock::time_point t0, bool force = false) {
        if (!m_on) return;
        const auto now = Clock::now();
        if (!force && now - m_last < 250ms) return;
        m_last = now;
        const double s = std::chrono::duration<double>(now - t0).count();
        const double bytes = static_cast<double>(player.wire_bytes());
        char text[160];
        std::snprintf(text, sizeof text,
                      "fovea-client: %.2f MB, %llu nodes, rate %u complete, %.1f Mbit/s",
                      bytes / 1e6, static_cast<unsigned long long>(player.store().node_count()),
                      player.store().complete_rate(), s > 0 ? bytes * 8 / s / 1e6 : 0.0);
        m_err << (m_tty ? "\r" : "") << text << (m_tty ? "\x1b[K" : "\n") << std::flush;
        m_wrote = true;
    }
    /// Ends the line on a terminal, so what follows starts on its own.
    void end() {
        if (m_on && m_tty && m_wrote) m_err << "\n";
    }

  private:
    bool m_on, m_tty;
    bool m_wrote = false;
    std::ostream& m_err;
    Clock::time_point m_last{};
};

// `fovea` nullopt: the volume's centre, from the catalog (as fovea-view opens).
int stream(const std::string& server, const Access& access, const std::string& dataset,
           const std::optional<proto::FoveaSpec>& fovea, const Until& until, std::uint64_t bandwidth_bps,
           double quantize, const std::string& record_path, PlayerOptions options, bool progress,
           std::istream& in, std::ostream& out, std::ostream& err) {
    ProgressLine progress_line(progress, err);
    const auto [host, port] = parse_host_port(server);
    const auto t0 = Clock::now();
    auto connection = Connection::connect(host, port, 5s, access.tls);
    std::optional<RecordingFile> recording;
    if (!record_path.empty()) {
        // `--out out/ --record out/ch2.fvs` on a fresh checkout: the folders come first.
        const std::filesystem::path parent = std::filesystem::path(record_path).parent_path();
        std::error_code ignored;
        if (!parent.empty()) std::filesystem::create_directories(parent, ignored);
        recording.emplace(record_path, unix_micros());
    }
    Player player(options);
    // Ticks: render tick T once the receiver has caught up with T (see player.hpp).
    const auto every_us = static_cast<std::uint64_t>(options.every.count()) * 1000;
    std::uint64_t tick = every_us;
    // Feeds one arrival as a replay does, first cutting the frame of each tick it comes after:
    // the handshake too, which on a loaded machine can outlast the first tick (then the live
    // run drew its first frame a tick earlier than its replay did).
    const auto feed_at_its_time = [&](const Arrival& a) {
        while (a.t_us > tick) {
            if (player.changed()) player.frame(tick);
            tick += every_us;
        }
        player.feed(a);
    };
    std::vector<std::uint8_t> raw;
    auto send = [&](const proto::Message& m) {
        connection->send(m);
        // One time for the record and the player, as the replay reads it.
        const std::uint64_t t = micros_since(t0);
        if (recording) {
            std::vector<std::uint8_t> frame;
            proto::append_message(frame, m);
            recording->append(t, true, frame);
        }
        feed_at_its_time({t, true, m, 0});
    };
    auto receive = [&]() {
        proto::Message m = connection->receive(30s, &raw);
        const std::uint64_t t = micros_since(t0);
        if (recording) recording->append(t, false, raw);
        feed_at_its_time({t, false, m, raw.size()});
        if (const auto* e = std::get_if<proto::Error>(&m)) throw NetError(e->sentence, e->code);
        return m;
    };
    // The reply a request must get, as expect_message checks it, but recorded and fed.
    auto receive_reply = [&]<class T>(std::type_identity<T>) {
        proto::Message m = receive();
        if (!std::holds_alternative<T>(m)) {
            throw NetError(std::string("unexpected ") +
                           proto::message_type_name(proto::message_type(m)) + " from the server");
        }
        return std::get<T>(std::move(m));
    };

    send(proto::make_hello("fovea-client", access.token));
    receive_reply(std::type_identity<proto::Welcome>{});
    proto::Open open;
    open.dataset = dataset;
    if (fovea) {
        open.fovea = *fovea;
    } else {
        // Recorded like every message, so a replay feeds the same records (the player
        // ignores the list).
        send(proto::ListDatasets{});
        const auto centre =
            centre_voxel(receive_reply(std::type_identity<proto::DatasetList>{}), dataset);
        // A name the catalog lacks still goes to Open: the server's refusal names the
        // closest names.
        open.fovea = voxel_spec(centre.value_or(Position3{0, 0, 0}));
    }
    open.bandwidth_bps = bandwidth_bps;
    open.quantization_step = quantize;
    if (until.kind == Until::rate) open.stop_rate = until.value;
    send(open);
    const Dims3 dims = receive_reply(std::type_identity<proto::Opened>{}).dims;

    Channel ch;
    std::thread receiver(receive_loop, std::ref(*connection), std::ref(ch), t0,
                         recording ? &*recording : nullptr, until, player.wire_bytes());
    // Fovea moves from standard input; detached, since a blocked read cannot be interrupted.
    std::thread([&in, &ch, dims, &err] {
        std::string line;
        while (std::getline(in, line)) {
            if (line.rfind("fovea ", 0) != 0) {
                if (!line.empty()) err << "fovea-client: ignoring '" << line << "' on stdin\n";
                continue;
            }
            try {
                const Position3 v =
                    checked_voxel(parse_voxel(line.substr(6), "fovea"), dims, "fovea");
                std::lock_guard lock(ch.mutex);
                if (ch.ended) break;
                ch.to_send.push_back(proto::SetFovea{voxel_spec(v)});
            } catch (const std::exception& e) {
                err << "fovea-client: " << e.what() << "\n";
            }
        }
    }).detach();

    std::uint64_t rates_seen = 0;
    std::string failure;
    // What the player cannot apply (a malformed stream) ends the session: the receiver is
    // stopped and joined before the error leaves, so nothing is left running.
    const auto stop_receiver = [&] {
        {
            std::lock_guard lock(ch.mutex);
            ch.stop = true;
        }
        receiver.join();
        connection->close();
    };
    // Feeds arrivals in order, first cutting the frame of each tick one comes after, as a
    // replay does.
    const auto feed_in_order = [&](std::deque<Arrival>& due) {
        for (auto& a : due) feed_at_its_time(a);
    };
    try {
        while (true) {
            // Tick T is due once nothing that arrives at or before T can still be on its way:
            // the receiver has timestamped something later, or waits for bytes now that T has
            // passed. The end of the stream does not wait for the tick, nor, with --cut rates,
            // a batch that completes a rate.
            std::unique_lock lock(ch.mutex);
            const auto rate_due = [&] {
                return player.options().cut_rates && ch.rate_completions > rates_seen;
            };
            const auto tick_time = t0 + std::chrono::microseconds(tick);
            ch.cv.wait_until(lock, tick_time, [&] { return ch.ended || rate_due(); });
            ch.cv.wait(lock, [&] {
                return ch.ended || rate_due() || ch.caught_up_us > tick ||
                       (ch.receiving && micros_since(t0) > tick);
            });
            const bool after_tick = !ch.arrivals.empty() && ch.arrivals.back().t_us > tick;
            if (ch.ended && !after_tick) {
                // Nothing after this tick: everything left goes into the final frame.
                std::deque<Arrival> rest;
                rest.swap(ch.arrivals);
                failure = ch.failure;
                lock.unlock();
                for (const auto& a : rest) player.feed(a);
                break;
            }
            std::deque<Arrival> due;
            if (rate_due()) {
                // Everything received so far, so the frame is as fresh as it can be; how much
                // that is depends on timing, hence the marker.
                due.swap(ch.arrivals);
                rates_seen = ch.rate_completions;
                lock.unlock();
                feed_in_order(due);
                if (player.rate_completed() && player.changed()) {
                    const std::uint64_t t = micros_since(t0);
                    player.frame(t, FrameCut::rate);
                    if (recording) {
                        std::lock_guard relock(ch.mutex);
                        recording->append_cut(t, player.fed());
                    }
                }
                continue;
            }
            while (!ch.arrivals.empty() && ch.arrivals.front().t_us <= tick) {
                due.push_back(std::move(ch.arrivals.front()));
                ch.arrivals.pop_front();
            }
            lock.unlock();
            feed_in_order(due);
            if (player.changed()) player.frame(tick);
            tick += every_us;
            progress_line.update(player, t0);
        }
    } catch (...) {
        progress_line.end();
        stop_receiver();
        throw;
    }
    receiver.join();
    player.finish(micros_since(t0));
    connection->close();
    progress_line.update(player, t0, true);
    progress_line.end();
    out << "received " << player.store().node_count() << " nodes (" << player.wire_bytes()
        << " bytes), complete rate " << player.store().complete_rate() << ", "
        << player.frames_written() << " frames"
        << (player.store().is_open() ? " and the final picture" : "") << " in "
        << options.out_dir.string() << "\n";
    if (!failure.empty()) {
        err << "fovea-client: " << failure << " — rendered and wrote what was received\n";
        return 1;
    }
    return 0;
}

}  // namespace

int run_headless(int argc, const char* const* argv, std::istream& in, std::ostream& out,
                 std::ostream& err) {
    CLI::App app{"fovea-client: stream a volume from fovea-server and render it headless"};
    app.fallthrough();
    app.require_subcommand(0, 1);
    CommonOptions o;
    VolumeArgs v;  // --server, --dataset, --fovea, --view, ... as fovea-view
    std::string until_text = "done", record, replay_file;
    double quantize = 0;
    add_volume_options(app, v);
    AccessArgs access_args;
    add_access_options(app, access_args);
    app.add_option("--turntable", o.player.turntable,
                   "after the stream, N pictures of the final volume turning once about the "
                   "view's up axis (turn_000.png …)")
        ->check(CLI::Range(0, 3600));
    add_tf_range_options(app, o.tf_range);
    app.add_option("--opacity-unit", o.player.opacity_unit,
                   "length of material a point's opacity refers to (default: smallest spacing)");
    add_picture_options(app, o.picture);
    app.add_flag("--slices", o.player.slices,
                 "also write the axial, coronal and sagittal slices through the fovea each frame "
                 "(slice_axial_00001.png …; patient's right on the left unless --neurological)");
    add_layout_option(app, o.layout, /*window=*/false);
    app.add_flag("--neurological", o.neurological,
                 "slices with the patient's right on the right (default: radiological)");
    app.add_flag("--annotate", o.player.annotate,
                 "draw context on every picture: a colour bar of the transfer function, a scale "
                 "bar in mm, orientation letters, the fovea crosshair and the rate, nodes and "
                 "bytes held (slices: letters, scale bar, crosshair)");
    bool quiet = false, force_progress = false;
    app.add_flag("--quiet", quiet, "no progress line (shown on a terminal by default)");
    app.add_flag("--progress", force_progress,
                 "a progress line even when stderr is not a terminal, one line per update");
    app.add_option("--oblique-tolerance", o.oblique_levels,
                   "oblique views: the error, in 8-bit levels, the adaptive renderer may leave "
                   "in the periphery when it interpolates (default 16; an eighth of it near the "
                   "fovea; 0: only between rays that agree exactly)")
        ->check(CLI::Range(0.0, 255.0));
    app.add_option("--every", o.every, "at most one frame per interval (default 100ms; a bare number is seconds)");
    app.add_option("--cut", o.cut,
                   "when frames are cut: ticks (default: every --every) or rates (also as soon "
                   "as a rate completes; recorded, so a replay cuts there too)");
    app.add_option("--until", until_text, "done (default), rate=R or bytes=B");
    app.add_option("--out", o.player.out_dir, "output folder (default out)");
    app.add_option("--format", o.player.format, "png (default) or exr");
    app.add_option("--record", record, "record the received frames to FILE.fvs");
    app.add_option("--save-volume", o.player.save_volume,
                   "write the held foveated volume (.nrrd, .nhdr, .nii, .nii.gz) at the end");
    app.add_option("--quantize", quantize, "lossy mode: quantisation step (default 0: lossless)")
        ->check(CLI::Range(0.0, 1e9));
    app.add_option("--threads", o.threads, "render threads (default: all cores)");
    CLI::App* list = app.add_subcommand("list", "the server's data sets and their facts");
    CLI::App* map_cmd =
        app.add_subcommand("map", "stream a map and draw it through the fisheye, smoothed");
    MapCommandOptions map_options;
    MapViewArgs map_args;  // --d, --gamma, --extent-km, --layers, --where, as fovea-view map
    std::string map_extent;
    add_map_options(*map_cmd, map_args);
    map_cmd->add_option("--fill", map_options.fill,
                        "fill regions by a property's value (id, layer, a feature property such "
                        "as name; region: one colour per region)");
    map_cmd->add_option("--names", map_options.names,
                        "write a property's value (e.g. name) inside each region that has room");
    CLI::App* replay_cmd = app.add_subcommand("replay", "render a recording, no server needed");
    replay_cmd->add_option("file", replay_file, "the .fvs recording")->required();
    // The picture options live on the main command (they mean the same everywhere): say so
    // where a user looks first.
    replay_cmd->footer(
        "It also takes fovea-client's picture options, before or after `replay`: --out, "
        "--view, --size, --layout, --tf, --window/--level, --window-preset, --tf-range, --labels, "
        "--renderer, --emphasis, --post-filter, --background, --every, --format, --turntable, "
        "--slices, --annotate (see fovea-client --help).");
    map_cmd->footer(
        "It also takes --server, --dataset, --fovea LON,LAT (degrees), --size, --out, --annotate "
        "(the fovea marked, the fisheye's scale) and the "
        "access options (--tls, --ca, --token-file) of fovea-client (see fovea-client --help).");
    if (const auto code = cli::parse(app, "fovea-client", argc, argv, out, err)) return *code;
    o.view = v.view;
    o.player.render.size = v.size;
    o.player.tf = v.tf;
    o.renderer = v.renderer;
    try {
        if (list->parsed()) {
            if (v.server.empty()) throw UsageError("list needs --server HOST:PORT");
            return list_datasets(v.server, access_args.resolve(), out);
        }
        if (map_cmd->parsed()) {
            if (v.server.empty() || v.dataset.empty() || v.fovea.empty()) {
                throw UsageError(
                    "map needs --server HOST:PORT, --dataset NAME and --fovea LON,LAT");
            }
            const auto pos = parse_vec3(v.fovea + ",0", "--fovea");
            if (pos[0] < -180 || pos[0] > 180 || pos[1] < -90 || pos[1] > 90) {
                throw UsageError("--fovea '" + v.fovea + "': expected LON,LAT in degrees");
            }
            map_options.distortion = map_args.distortion;
            map_options.smoothing.gamma = map_args.gamma;
            map_options.extent_km = map_args.extent_km;
            map_options.layers = map_args.layers;
            map_options.where = map_args.where;
            map_options.server = v.server;
            map_options.access = access_args.resolve();
            map_options.dataset = v.dataset;
            map_options.lon = pos[0];
            map_options.lat = pos[1];
            map_options.size_px = o.player.render.size > 0 ? o.player.render.size : 512;
            map_options.out_dir = o.player.out_dir;
            map_options.annotate = o.player.annotate;
            return run_map_command(map_options, out);
        }
        PlayerOptions options = resolve(o);
        if (replay_cmd->parsed()) return replay(replay_file, options, out, err);
        check_volume_stream(v);
        const Until until = parse_until(until_text);
        const std::uint64_t bps = v.bandwidth.empty() ? 0 : parse_bandwidth_bps(v.bandwidth);
        // A world fovea goes to the server as it is (PROTOCOL.md §3.5, kind 2): the server
        // and the player both resolve it through the data set's affine.
        std::optional<proto::FoveaSpec> spec;
        if (!v.fovea.empty()) spec = voxel_spec(parse_voxel(v.fovea, "--fovea"));
        if (!v.fovea_mm.empty()) {
            spec = proto::FoveaSpec{proto::FoveaKind::world_mm, parse_vec3(v.fovea_mm, "--fovea-mm")};
        }
        // On a terminal unless --quiet; --progress asks for it anywhere (logs, tests).
        const bool progress = !quiet && (force_progress || isatty(STDERR_FILENO));
        return stream(v.server, access_args.resolve(), v.dataset, spec, until, bps, quantize, record,
                      options, progress, in, out, err);
    } catch (const UsageError& e) {
        err << "fovea-client: " << e.what() << "\n";
        return 2;
    } catch (const NetError& e) {
        err << "fovea-client: " << e.what() << "\n";
        return refused_as_usage(e) ? 2 : 1;
    } catch (const std::exception& e) {
        err << "fovea-client: " << e.what() << "\n";
        return 1;
    }
}

}  // namespace fovea::client
