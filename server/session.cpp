#include "server/session.hpp"

#include <cmath>
#include <deque>
#include <optional>
#include <sstream>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/util/errors.hpp"
#include "common/util/log_text.hpp"
#include "proto/node_codec.hpp"
#include "server/stream_builder.hpp"

#ifdef __GLIBC__
#include <malloc.h>
#endif

namespace fovea::server {

namespace asio = boost::asio;
using asio::awaitable;
using asio::use_awaitable;
using asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using namespace fovea::common;

void SessionRegistry::add(const std::shared_ptr<Handle>& s) {
    std::lock_guard lock(m_mutex);
    m_sessions.push_back(s);
}

void SessionRegistry::remove(const Handle* s) {
    std::lock_guard lock(m_mutex);
    std::erase_if(m_sessions, [s](const auto& w) {
        auto p = w.lock();
        return !p || p.get() == s;
    });
}

void SessionRegistry::shut_down_all() {
    std::vector<std::shared_ptr<Handle>> live;
    {
        std::lock_guard lock(m_mutex);
        for (auto& w : m_sessions)
            if (auto p = w.lock()) live.push_back(p);
    }
    for (auto& s : live) s->shut_down();
}

std::size_t SessionRegistry::size() {
    std::lock_guard lock(m_mutex);
    return m_sessions.size();
}

namespace {

// Client messages are small; anything longer is refused before it is buffered.
constexpr std::uint32_t max_client_payload = 64 * 1024;

std::string address_of(const tcp::socket& socket) {
    boost::system::error_code ec;
    const auto ep = socket.remote_endpoint(ec);
    return ec ? "?" : ep.address().to_string();
}

std::string describe(const tcp::socket& socket) {
    boost::system::error_code ec;
    const auto ep = socket.remote_endpoint(ec);
    if (ec) return "?";
    std::ostringstream s;
    s << ep;
    return s.str();
}

class Session final : public SessionRegistry::Handle, public std::enable_shared_from_this<Session> {
  public:
    Session(tcp::socket socket, std::shared_ptr<ServerContext> context,
            std::shared_ptr<SessionRegistry> registry, std::shared_ptr<asio::ssl::context> tls)
        : m_link(std::move(socket), std::move(tls)),
          m_context(std::move(context)),
          m_registry(std::move(registry)),
          m_wake(m_link.get_executor()),
          m_pace(m_link.get_executor()),
          m_watchdog(m_link.get_executor()),
          m_read_gate(m_link.get_executor()),
          m_decoder(max_client_payload),
          m_id(m_context->next_session_id++),
          m_peer(describe(m_link.socket())),
          m_address(address_of(m_link.socket())),
          m_started(Clock::now()),
          m_control(m_context->config.limits),
          m_clock(m_context->config.limits, m_started) {}

    void start() {
        const int active = ++m_context->active_sessions;
        m_counted = true;
        auto self = shared_from_this();
        log("session " + std::to_string(m_id) + " from " + m_peer + " opened" +
            (m_link.is_tls() ? " over TLS" : "") + " (" + std::to_string(active) + " active)");
        const int from_address = m_context->addresses.add(m_address);
        m_address_counted = true;
        const int per_address = m_context->config.max_per_address;
        if (active > m_context->config.max_clients) {
            fail(proto::ErrorCode::server_busy, "the server already serves " +
                                                    std::to_string(m_context->config.max_clients) +
                                                    " clients (--max-clients); try again later");
        } else if (per_address > 0 && from_address > per_address) {
            fail(proto::ErrorCode::server_busy,
                 "the server already serves " + std::to_string(per_address) +
                     " clients from this address (--max-per-address); try again later");
        }
        asio::co_spawn(
            m_link.get_executor(), [self]() { return self->reader(); }, asio::detached);
        asio::co_spawn(
            m_link.get_executor(), [self]() { return self->writer(); }, asio::detached);
        asio::co_spawn(
            m_link.get_executor(), [self]() { return self->watchdog(); }, asio::detached);
    }

    void shut_down() override {
        auto self = shared_from_this();
        asio::post(m_link.get_executor(), [self] {
            // Before the TLS handshake no Error can reach the client: just close.
            if (!self->m_ready) return self->close_now();
            self->fail(proto::ErrorCode::shutting_down, "the server is shutting down");
        });
    }

    ~Session() override {
        if (m_counted) --m_context->active_sessions;
        if (m_address_counted) m_context->addresses.remove(m_address);
#ifdef __GLIBC__
        // glibc keeps freed heap for reuse; after a session that queued much, hand it back so
        // a burst of such sessions does not leave the server at its high-water mark.
        if (m_control.peak_bytes() > m_context->config.limits.control_soft_bytes) {
            ::malloc_trim(0);
        }
#endif
    }

  private:
    void log(const std::string& line) { m_context->log(line); }

    // Queues a control message ahead of any node batch and wakes the writer. A client that
    // asks faster than it reads is stopped by the reader's back-pressure first; the hard cap
    // only catches answers too big to queue at all.
    void send(const proto::Message& message) {
        std::vector<std::uint8_t> frame;
        proto::append_message(frame, message, m_version);
        if (!m_control.push(std::move(frame))) {
            return fail(proto::ErrorCode::server_busy,
                        "more than " + std::to_string(m_context->config.limits.control_hard_bytes) +
                            " bytes of answers queued unread");
        }
        m_wake.cancel();
    }

    // Ends the session: the Error goes out first, then the connection closes. Every timer the
    // writer or reader may wait in is cancelled, so the Error is not held up behind a pace.
    void fail(proto::ErrorCode code, const std::string& sentence) {
        if (m_closing) return;
        log("session " + std::to_string(m_id) + ": error " +
            std::to_string(static_cast<int>(code)) + ": " + sentence);
        std::vector<std::uint8_t> frame;
        proto::append_message(frame, proto::Error{code, sentence});
        m_control.push_final(std::move(frame));
        stop_soon();
    }

    // Flush what is queued, then close.
    void stop_soon() {
        m_closing = true;
        m_wake.cancel();
        m_pace.cancel();
        m_read_gate.cancel();
    }

    void close_now() {
        if (m_closed) return;
        m_closed = true;
        m_closing = true;
        m_link.close();
        m_wake.cancel();
        m_pace.cancel();
        m_watchdog.cancel();
        m_read_gate.cancel();
        log_figures();
        m_control.release();
        m_registry->remove(this);
    }

    void log_figures() {
        const double s = std::chrono::duration<double>(Clock::now() - m_started).count();
        std::ostringstream line;
        line << "session " << m_id << " from " << m_peer << " closed after " << s << " s";
        if (m_stream) {
            const SessionFigures f = m_stream->figures();
            line << ": " << m_stream->dataset() << ", " << f.nodes << " nodes in " << f.batches
                 << " batches, " << f.coefficient_bytes << " coefficient bytes, " << m_wire_bytes
                 << " bytes on the wire, " << f.fovea_moves << " fovea moves (" << f.fovea_applied
                 << " applied), " << m_stream->limits_received() << " limit changes ("
                 << m_stream->limits_applied() << " applied), complete rate "
                 << m_stream->complete_rate();
        }
        line << "; " << m_frames_in << " frames in, control queue peak " << m_control.peak_bytes()
             << " bytes, reading paused " << m_read_pauses << " times";
        log(line.str());
        ++m_context->sessions_served;
    }

    awaitable<void> reader() {
        // The writer holds what is queued (a server_busy Error, say) until the handshake is
        // done; the watchdog's hello deadline bounds a handshake that never comes.
        try {
            co_await m_link.handshake();
        } catch (const boost::system::system_error& e) {
            if (!m_closed) {
                log("session " + std::to_string(m_id) + " from " + m_peer +
                    ": TLS handshake failed: " + printable_for_log(e.code().message(), 200));
                close_now();
            }
            co_return;
        }
        m_ready = true;
        m_wake.cancel();
        std::array<std::uint8_t, 16384> buffer;
        try {
            while (!m_closing) {
                // Frames already buffered are handled before more is read, and none while the
                // client leaves too many answers unread: then the reader waits, the kernel's
                // receive buffer fills and TCP stops the client.
                proto::Frame frame;
                bool partial = false;
                while (!m_closing) {
                    if (m_control.over_soft()) break;
                    const proto::DecodeStatus status = m_decoder.next(frame);
                    if (status == proto::DecodeStatus::need_more) {
                        partial = m_decoder.buffered() > 0;
                        break;
                    }
                    if (status != proto::DecodeStatus::ok) {
                        fail(proto::error_code_for(status),
                             std::string("bad frame from the client: ") + proto::to_string(status));
                        break;
                    }
                    ++m_frames_in;
                    m_clock.on_frame(Clock::now());
                    handle(frame);
                }
                if (m_closing) break;
                if (m_control.over_soft()) {
                    // The frames held back are the server's delay, not the client's.
                    m_clock.on_bytes(Clock::now(), false);
                    ++m_read_pauses;
                    m_read_gate.expires_at(Clock::time_point::max());
                    boost::system::error_code ec;
                    co_await m_read_gate.async_wait(asio::redirect_error(use_awaitable, ec));
                    continue;
                }
                m_clock.on_bytes(Clock::now(), partial);
                const std::size_t n = co_await m_link.read_some(asio::buffer(buffer));
                m_decoder.feed({buffer.data(), n});
                m_clock.on_bytes(Clock::now(), true);
            }
        } catch (const boost::system::system_error& e) {
            // The peer went away (EOF, reset) or the socket was closed here.
            if (!m_closing) stop_soon();
        } catch (const std::exception& e) {
            fail(proto::ErrorCode::internal, std::string("internal error: ") + e.what());
        }
    }

    void handle(const proto::Frame& frame) {
        proto::Message message;
        std::string why;
        const proto::DecodeStatus status = proto::decode_message(frame, message, &why, m_version);
        if (status != proto::DecodeStatus::ok) {
            fail(proto::error_code_for(status),
                 std::string("malformed ") + proto::message_type_name(frame.type) + ": " + why);
            return;
        }
        std::visit([this](auto& m) { on(m); }, message);
    }

    template <class M>
    void on(const M&) {
        fail(proto::ErrorCode::unexpected_message,
             std::string("a client does not send ") +
                 proto::message_type_name(proto::message_type(proto::Message{M{}})));
    }

    void on(const proto::Hello& hello) {
        if (m_hello) return fail(proto::ErrorCode::unexpected_message, "Hello sent twice");
        const std::optional<std::uint16_t> version = proto::negotiate_version(hello);
        if (!version) {
            return fail(proto::ErrorCode::unsupported_version, proto::version_refusal(hello));
        }
        if (!token_matches(hello.token)) {
            return fail(proto::ErrorCode::unauthorized,
                        hello.token.empty() ? "this server needs a token" : "wrong token");
        }
        m_hello = true;
        m_version = *version;
        m_clock.on_hello();
        // The name is the client's to choose: escaped, so it cannot forge or colour log lines.
        m_client = printable_for_log(hello.client_name);
        log("session " + std::to_string(m_id) + ": hello from " + m_client);
        send(proto::Welcome{m_version, m_context->config.name, max_client_payload,
                            m_context->config.batch_nodes});
    }

    bool token_matches(const std::string& given) const {
        const std::string& want = m_context->config.token;
        if (want.empty()) return true;
        // Compare every byte, so the time taken does not tell how much matched.
        unsigned diff = given.size() != want.size();
        for (std::size_t i = 0; i < want.size(); ++i) {
            diff |= static_cast<unsigned char>(want[i]) ^
                    static_cast<unsigned char>(i < given.size() ? given[i] : 0);
        }
        return diff == 0;
    }

    bool require_hello() {
        if (!m_hello) fail(proto::ErrorCode::unexpected_message, "the first message must be Hello");
        return m_hello;
    }

    bool require_stream(const char* what) {
        if (!require_hello()) return false;
        if (!m_stream) {
            fail(proto::ErrorCode::unexpected_message, std::string(what) + " before Open");
        }
        return m_stream.has_value();
    }

    // The pace asked in Open or SetLimits, or nullopt (and the session failed) below the
    // server's minimum: a pace of a few bits/s would hold a slot for ever in the pacing timer.
    std::optional<std::uint64_t> pace_for(std::uint64_t asked_bps) {
        const auto& config = m_context->config;
        const auto pace =
            session_pace(config.bandwidth_bps, asked_bps, config.limits.min_bandwidth_bps);
        if (!pace) {
            fail(proto::ErrorCode::bad_argument,
                 "bandwidth_bps " + std::to_string(asked_bps) +
                     " is below this server's minimum of " +
                     std::to_string(config.limits.min_bandwidth_bps) +
                     " bit/s (--min-bandwidth); ask 0 for no cap");
        }
        return pace;
    }

    BuildOptions build_options() const {
        // Version 2 sessions get the modelled encoding (PROTOCOL.md §4.6) where it applies.
        return {m_context->config.batch_nodes, m_context->config.batch_tiles,
                m_context->config.zstd_level, m_version >= 2 && m_context->config.modelled};
    }

    void on(const proto::ListDatasets&) {
        if (!require_hello()) return;
        proto::DatasetList list;
        for (const auto& entry : m_context->catalog.entries()) {
            const auto it = m_context->volumes.find(entry.name);
            if (it == m_context->volumes.end()) continue;
            const ServedVolume& v = *it->second;
            list.datasets.push_back({entry.name, entry.kind, v.header().layout.dims(),
                                     v.header().type, v.header().spacing,
                                     static_cast<std::uint8_t>(v.header().layout.levels()),
                                     v.value_min(), v.value_max(),
                                     proto::DisplayRange{v.display_lo(), v.display_hi()}});
        }
        for (const auto& entry : m_context->catalog.entries()) {
            const auto it = m_context->maps.find(entry.name);
            if (it == m_context->maps.end()) continue;
            const auto& p = *it->second;
            const std::uint32_t tiles = std::uint32_t{1} << (p.zooms() - 1);
            proto::DatasetInfo info;
            info.name = entry.name;
            info.kind = proto::DatasetKind::map;
            info.map = {static_cast<std::uint8_t>(p.zooms()), tiles,
                        p.opened().side_deg / double(tiles), p.topology().features.size()};
            list.datasets.push_back(std::move(info));
        }
        send(list);
    }

    std::optional<FoveaPoint<3>> fovea_point(const proto::FoveaSpec& spec,
                                             const WaveletHeader& header) {
        const Dims3& dims = header.layout.dims();
        if (spec.kind == proto::FoveaKind::world_mm) {
            try {
                return fovea_from_voxel(voxel_from_world(
                    {spec.value[0], spec.value[1], spec.value[2]}, header.affine, dims, "fovea"));
            } catch (const UsageError& e) {
                fail(proto::ErrorCode::bad_fovea, e.what());
                return std::nullopt;
            }
        }
        if (spec.kind != proto::FoveaKind::voxel) {
            fail(proto::ErrorCode::bad_fovea,
                 "a volume's fovea is a voxel index i,j,k or a world position in mm");
            return std::nullopt;
        }
        Position3 voxel{};
        for (int i = 0; i < 3; ++i) {
            const double v = spec.value[i];
            if (v != std::floor(v) || v < 0 || v >= static_cast<double>(dims[i])) {
                std::ostringstream s;
                s << "fovea " << spec.value[0] << "," << spec.value[1] << "," << spec.value[2]
                  << " is not a voxel of the volume (dims " << dims[0] << "x" << dims[1] << "x"
                  << dims[2] << ")";
                fail(proto::ErrorCode::bad_fovea, s.str());
                return std::nullopt;
            }
            voxel[i] = static_cast<std::int64_t>(v);
        }
        return fovea_from_voxel(voxel);
    }

    void on(const proto::Open& open) {
        if (!require_hello()) return;
        if (m_stream) return fail(proto::ErrorCode::unexpected_message, "Open sent twice");
        if (const auto why = invalid_name_reason(open.dataset)) {
            return fail(proto::ErrorCode::invalid_name,
                        "data set '" + printable_for_log(open.dataset) + "': " + *why);
        }
        if (const auto map = m_context->maps.find(open.dataset); map != m_context->maps.end()) {
            return open_map(open, map->second);
        }
        const auto it = m_context->volumes.find(open.dataset);
        if (it == m_context->volumes.end()) {
            std::vector<std::string> names;
            for (const auto& [name, v] : m_context->volumes) names.push_back(name);
            for (const auto& [name, m] : m_context->maps) names.push_back(name);
            const auto near = closest_names(open.dataset, names);
            std::string hint;
            for (const auto& name : near) hint += (hint.empty() ? "; the closest: " : ", ") + name;
            return fail(proto::ErrorCode::unknown_dataset,
                        "no data set named '" + printable_for_log(open.dataset) + "'" + hint +
                            " (`fovea-client list` names them all)");
        }
        const ServedVolume& volume = *it->second;
        const WaveletHeader& header = volume.header();
        const auto fovea = fovea_point(open.fovea, header);
        if (!fovea) return;

        const auto pace = pace_for(open.bandwidth_bps);
        if (!pace) return;

        proto::Opened opened;
        opened.dims = header.layout.dims();
        opened.padded = header.layout.padded();
        opened.levels = static_cast<std::uint8_t>(header.layout.levels());
        opened.spacing = header.spacing;
        opened.affine = header.affine.m;
        opened.type = header.type;
        opened.coefficients = volume.coefficient_type();
        opened.value_min = volume.value_min();
        opened.value_max = volume.value_max();
        opened.display = proto::DisplayRange{volume.display_lo(), volume.display_hi()};
        opened.total_nodes = volume.total_nodes();
        if (volume.coefficient_type() == proto::CoefficientType::f32) {
            opened.approximation = proto::encode_coefficients<float>(volume.approximation<float>(),
                                                                     m_context->config.zstd_level);
        } else {
            opened.approximation = proto::encode_coefficients<std::int32_t>(
                volume.approximation<std::int32_t>(), m_context->config.zstd_level);
        }
        m_stream.emplace(open.dataset, it->second, *fovea, StreamLimits{*pace, open.stop_rate},
                         open.quantization_step, build_options(), Clock::now());
        log("session " + std::to_string(m_id) + " (" + m_client + ") opened " + open.dataset +
            " at fovea " + std::to_string(int((*fovea)[0])) + "," +
            std::to_string(int((*fovea)[1])) + "," + std::to_string(int((*fovea)[2])) +
            (*pace ? ", capped at " + std::to_string(*pace) + " bit/s" : ""));
        send(opened);
    }

    std::optional<FoveaPoint<2>> map_fovea(const proto::FoveaSpec& spec, const ServedMap& map) {
        const double lon = spec.value[0], lat = spec.value[1];
        if (spec.kind != proto::FoveaKind::lon_lat) {
            // Most likely a volume client pointed at a map: say which program opens maps.
            fail(proto::ErrorCode::bad_fovea,
                 "this data set is a map: its fovea is a longitude and latitude in degrees "
                 "(`fovea-client map --dataset NAME --fovea LON,LAT`), not a voxel or mm");
            return std::nullopt;
        }
        if (lon < -180 || lon > 180 || lat < -90 || lat > 90) {
            fail(proto::ErrorCode::bad_fovea,
                 "a map's fovea is a longitude and latitude in degrees (longitude in "
                 "[-180, 180], latitude in [-90, 90])");
            return std::nullopt;
        }
        return map.fovea_point({lon, lat});
    }

    void open_map(const proto::Open& open, const std::shared_ptr<const ServedMap>& map) {
        const auto fovea = map_fovea(open.fovea, *map);
        if (!fovea) return;
        const auto pace = pace_for(open.bandwidth_bps);
        if (!pace) return;
        m_stream.emplace(open.dataset, map, *fovea, StreamLimits{*pace, open.stop_rate},
                         build_options(), Clock::now());
        log("session " + std::to_string(m_id) + " (" + m_client + ") opened map " + open.dataset +
            " at " + std::to_string(open.fovea.value[0]) + "," +
            std::to_string(open.fovea.value[1]));
        send(map->opened());
    }

    // SetFovea and SetLimits are checked here, cheaply, and applied by the writer before its
    // next frame: a flood of them costs one re-aim per batch, not one per message.
    void on(const proto::SetFovea& set) {
        if (!require_stream("SetFovea")) return;
        if (m_stream->is_map()) {
            const auto fovea = map_fovea(set.fovea, *m_context->maps.at(m_stream->dataset()));
            if (!fovea) return;
            m_stream->set_fovea({(*fovea)[0], (*fovea)[1], 0});
        } else {
            const auto fovea =
                fovea_point(set.fovea, m_context->volumes.at(m_stream->dataset())->header());
            if (!fovea) return;
            m_stream->set_fovea(*fovea);
        }
        m_wake.cancel();
    }

    void on(const proto::SetLimits& limits) {
        if (!require_stream("SetLimits")) return;
        const auto pace = pace_for(limits.bandwidth_bps);
        if (!pace) return;
        m_stream->set_limits(StreamLimits{*pace, limits.stop_rate});
        m_wake.cancel();
    }

    void on(const proto::Pause&) {
        if (!require_stream("Pause")) return;
        m_paused = true;
    }

    void on(const proto::Resume&) {
        if (!require_stream("Resume")) return;
        m_paused = false;
        m_wake.cancel();
    }

    void on(const proto::Close&) { stop_soon(); }

    void on(const proto::Error& error) {
        log("session " + std::to_string(m_id) + ": the client reports error " +
            std::to_string(static_cast<int>(error.code)) + ": " +
            printable_for_log(error.sentence, 512));
        stop_soon();
    }

    bool streaming() { return m_stream && !m_paused && !m_closing && m_stream->has_frame(); }

    // Something to send: the stall deadline runs.
    bool busy() { return m_write_started || m_pacing || !m_control.empty() || streaming(); }

    awaitable<void> write(const std::vector<std::uint8_t>& frame) {
        m_write_started = Clock::now();
        co_await m_link.write(asio::buffer(frame));
        m_write_started.reset();
        m_clock.on_written(Clock::now());
        m_wire_bytes += frame.size();
    }

    awaitable<void> writer() {
        try {
            while (!m_closed) {
                if (!m_ready) {
                    m_wake.expires_at(Clock::time_point::max());
                    boost::system::error_code ec;
                    co_await m_wake.async_wait(asio::redirect_error(use_awaitable, ec));
                    continue;
                }
                if (!m_control.empty()) {
                    const std::vector<std::uint8_t> frame = m_control.pop();
                    if (!m_control.over_soft()) m_read_gate.cancel();
                    co_await write(frame);
                    continue;
                }
                if (m_closing) break;
                if (streaming()) {
                    const std::vector<std::uint8_t> frame = m_stream->next_frame(Clock::now());
                    Pacer& pacer = m_stream->pacer();
                    const auto delay = pacer.delay(frame.size(), Clock::now());
                    if (delay > Clock::duration::zero()) {
                        m_pacing = true;
                        m_pace.expires_after(delay);
                        boost::system::error_code ec;
                        co_await m_pace.async_wait(asio::redirect_error(use_awaitable, ec));
                        m_pacing = false;
                    }
                    // A session ended during the wait sends its Error, not the batch.
                    if (m_closing) continue;
                    pacer.consume(frame.size(), Clock::now());
                    co_await write(frame);
                    continue;
                }
                m_wake.expires_at(Clock::time_point::max());
                boost::system::error_code ec;
                co_await m_wake.async_wait(asio::redirect_error(use_awaitable, ec));
            }
        } catch (const boost::system::system_error&) {
            // The peer went away; nothing more can be sent.
        } catch (const std::exception& e) {
            log("session " + std::to_string(m_id) + ": internal error: " + e.what());
        }
        close_now();
    }

    awaitable<void> watchdog() {
        const SessionLimits& limits = m_context->config.limits;
        const auto tick = std::max<Clock::duration>(
            std::chrono::milliseconds(20), std::min({limits.hello_timeout, limits.idle_timeout,
                                                     limits.stall_timeout, limits.frame_timeout}) /
                                               4);
        while (!m_closed) {
            m_watchdog.expires_after(tick);
            boost::system::error_code ec;
            co_await m_watchdog.async_wait(asio::redirect_error(use_awaitable, ec));
            if (m_closed) break;
            const Deadline deadline = m_clock.check(Clock::now(), busy());
            if (deadline != Deadline::none && !m_ready) {
                log("session " + std::to_string(m_id) + " from " + m_peer +
                    ": no TLS handshake within the hello timeout; closing");
                close_now();
                co_return;
            }
            switch (deadline) {
                case Deadline::none:
                    break;
                case Deadline::stall:
                    log("session " + std::to_string(m_id) +
                        ": error 13: the client stopped reading (stall timeout, " +
                        std::to_string(m_control.bytes()) + " control bytes unsent); closing");
                    close_now();
                    co_return;
                case Deadline::hello:
                    fail(proto::ErrorCode::timeout, "no Hello within the hello timeout");
                    break;
                case Deadline::frame:
                    fail(proto::ErrorCode::timeout,
                         "a frame was not finished within the frame timeout");
                    break;
                case Deadline::idle:
                    fail(proto::ErrorCode::timeout, "idle for longer than the idle timeout");
                    break;
            }
        }
    }

    SessionStream m_link;  // plain TCP or TLS
    std::shared_ptr<ServerContext> m_context;
    std::shared_ptr<SessionRegistry> m_registry;
    asio::steady_timer m_wake, m_pace, m_watchdog, m_read_gate;
    proto::FrameDecoder m_decoder;
    std::uint64_t m_id;
    std::string m_peer;
    std::string m_address;
    std::string m_client;
    Clock::time_point m_started;
    std::optional<Clock::time_point> m_write_started;
    ControlQueue m_control;
    SessionClock m_clock;
    std::optional<StreamBuilder> m_stream;
    bool m_ready = false;  // the TLS handshake is done (at once over plain TCP)
    bool m_hello = false;
    std::uint16_t m_version = proto::min_protocol_version;
    bool m_paused = false;
    bool m_pacing = false;
    bool m_closing = false;
    bool m_closed = false;
    bool m_counted = false;
    bool m_address_counted = false;
    std::uint64_t m_wire_bytes = 0;
    std::uint64_t m_frames_in = 0;
    std::uint64_t m_read_pauses = 0;
};

}  // namespace

void start_session(tcp::socket socket, std::shared_ptr<ServerContext> context,
                   std::shared_ptr<SessionRegistry> registry,
                   std::shared_ptr<asio::ssl::context> tls) {
    auto session =
        std::make_shared<Session>(std::move(socket), std::move(context), registry, std::move(tls));
    registry->add(session);
    session->start();
}

}  // namespace fovea::server
