#include "server/session.hpp"

#include <cmath>
#include <deque>
#include <optional>
#include <sstream>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/util/errors.hpp"
#include "proto/node_codec.hpp"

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

std::string describe(const tcp::socket& socket) {
    boost::system::error_code ec;
    const auto ep = socket.remote_endpoint(ec);
    if (ec) return "?";
    std::ostringstream s;
    s << ep;
    return s.str();
}

// What one Open starts: the data set, its scheduler and the pacing state.
struct Stream {
    std::string dataset;
    std::shared_ptr<const ServedVolume> volume;  // a volume stream, or
    std::shared_ptr<const ServedMap> map;        // a map stream
    std::optional<FovealScheduler<3>> scheduler;
    std::optional<FovealScheduler<2>> tiles;

    bool done() { return map ? tiles->done() : scheduler->done(); }
    int complete_rate() { return map ? tiles->complete_rate() : scheduler->complete_rate(); }
    std::uint64_t bandwidth_bps = 0;
    double quantization_step = 0;
    std::uint32_t batch_nodes = 0;
    double tokens = 0;  // token bucket, bytes
    Clock::time_point refilled = Clock::now();
    bool paused = false;
    bool done_sent = false;
};

class Session final : public SessionRegistry::Handle, public std::enable_shared_from_this<Session> {
  public:
    Session(tcp::socket socket, std::shared_ptr<ServerContext> context,
            std::shared_ptr<SessionRegistry> registry)
        : m_socket(std::move(socket)),
          m_context(std::move(context)),
          m_registry(std::move(registry)),
          m_wake(m_socket.get_executor()),
          m_pace(m_socket.get_executor()),
          m_watchdog(m_socket.get_executor()),
          m_decoder(max_client_payload),
          m_id(m_context->next_session_id++),
          m_peer(describe(m_socket)),
          m_started(Clock::now()) {
        m_last_read = m_started;
    }

    void start() {
        const int active = ++m_context->active_sessions;
        m_counted = true;
        auto self = shared_from_this();
        log("session " + std::to_string(m_id) + " from " + m_peer + " opened (" +
            std::to_string(active) + " active)");
        if (active > m_context->config.max_clients) {
            fail(proto::ErrorCode::server_busy, "the server already serves " +
                                                    std::to_string(m_context->config.max_clients) +
                                                    " clients (--max-clients); try again later");
        }
        asio::co_spawn(
            m_socket.get_executor(), [self]() { return self->reader(); }, asio::detached);
        asio::co_spawn(
            m_socket.get_executor(), [self]() { return self->writer(); }, asio::detached);
        asio::co_spawn(
            m_socket.get_executor(), [self]() { return self->watchdog(); }, asio::detached);
    }

    void shut_down() override {
        auto self = shared_from_this();
        asio::post(m_socket.get_executor(), [self] {
            self->fail(proto::ErrorCode::shutting_down, "the server is shutting down");
        });
    }

    ~Session() override {
        if (m_counted) --m_context->active_sessions;
    }

  private:
    void log(const std::string& line) { m_context->log(line); }

    // Queues a control message ahead of any node batch and wakes the writer.
    void send(const proto::Message& message) {
        std::vector<std::uint8_t> frame;
        proto::append_message(frame, message);
        m_control.push_back(std::move(frame));
        m_wake.cancel();
    }

    // Ends the session: the Error goes out first, then the connection closes.
    void fail(proto::ErrorCode code, const std::string& sentence) {
        if (m_closing) return;
        log("session " + std::to_string(m_id) + ": error " +
            std::to_string(static_cast<int>(code)) + ": " + sentence);
        send(proto::Error{code, sentence});
        m_closing = true;
        m_wake.cancel();
    }

    void close_now() {
        if (m_closed) return;
        m_closed = true;
        m_closing = true;
        boost::system::error_code ec;
        m_socket.shutdown(tcp::socket::shutdown_both, ec);
        m_socket.close(ec);
        m_wake.cancel();
        m_pace.cancel();
        m_watchdog.cancel();
        log_figures();
        m_registry->remove(this);
    }

    void log_figures() {
        const double s = std::chrono::duration<double>(Clock::now() - m_started).count();
        std::ostringstream line;
        line << "session " << m_id << " from " << m_peer << " closed after " << s << " s";
        if (m_stream) {
            line << ": " << m_stream->dataset << ", " << m_figures.nodes << " nodes in "
                 << m_figures.batches << " batches, " << m_figures.coefficient_bytes
                 << " coefficient bytes, " << m_figures.wire_bytes << " bytes on the wire, "
                 << m_figures.fovea_moves << " fovea moves, complete rate "
                 << m_stream->complete_rate();
        }
        log(line.str());
        ++m_context->sessions_served;
    }

    awaitable<void> reader() {
        std::array<std::uint8_t, 16384> buffer;
        try {
            while (!m_closing) {
                const std::size_t n =
                    co_await m_socket.async_read_some(asio::buffer(buffer), use_awaitable);
                m_last_read = Clock::now();
                m_decoder.feed({buffer.data(), n});
                proto::Frame frame;
                while (!m_closing) {
                    const proto::DecodeStatus status = m_decoder.next(frame);
                    if (status == proto::DecodeStatus::need_more) break;
                    if (status != proto::DecodeStatus::ok) {
                        fail(proto::error_code_for(status),
                             std::string("bad frame from the client: ") + proto::to_string(status));
                        break;
                    }
                    handle(frame);
                }
            }
        } catch (const boost::system::system_error& e) {
            // The peer went away (EOF, reset) or the socket was closed here.
            if (!m_closing) {
                m_closing = true;
                m_wake.cancel();
            }
        } catch (const std::exception& e) {
            fail(proto::ErrorCode::internal, std::string("internal error: ") + e.what());
        }
    }

    void handle(const proto::Frame& frame) {
        proto::Message message;
        std::string why;
        const proto::DecodeStatus status = proto::decode_message(frame, message, &why);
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
        if (hello.min_version > proto::protocol_version ||
            hello.max_version < proto::protocol_version) {
            return fail(proto::ErrorCode::unsupported_version,
                        "the client speaks versions " + std::to_string(hello.min_version) + "–" +
                            std::to_string(hello.max_version) + ", this server speaks " +
                            std::to_string(proto::protocol_version));
        }
        if (!token_matches(hello.token)) {
            return fail(proto::ErrorCode::unauthorized,
                        hello.token.empty() ? "this server needs a token" : "wrong token");
        }
        m_hello = true;
        m_client = hello.client_name;
        send(proto::Welcome{proto::protocol_version, m_context->config.name, max_client_payload,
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
                                     v.value_min(), v.value_max()});
        }
        for (const auto& entry : m_context->catalog.entries()) {
            const auto it = m_context->maps.find(entry.name);
            if (it == m_context->maps.end()) continue;
            const auto& p = *it->second;
            // A map's "dims" are its finest zoom's tiles per side; its levels are the zooms.
            const std::int64_t tiles = std::int64_t{1} << (p.zooms() - 1);
            const double tile_deg = p.opened().side_deg / double(tiles);
            list.datasets.push_back({entry.name,
                                     proto::DatasetKind::map,
                                     {tiles, tiles, 1},
                                     ScalarType::u8,
                                     {tile_deg, tile_deg, 1},
                                     static_cast<std::uint8_t>(p.zooms()),
                                     0,
                                     double(it->second->topology().features.size())});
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

    // The pace a session gets: the smaller of the server's cap and the one asked (0: none);
    // a capped batch takes about 20 ms on the wire (~12 bytes a node compressed), so a fovea
    // move takes effect within one batch.
    void set_pace(Stream& st, std::uint64_t asked_bps) const {
        const std::uint64_t server_cap = m_context->config.bandwidth_bps;
        st.bandwidth_bps = server_cap == 0  ? asked_bps
                           : asked_bps == 0 ? server_cap
                                            : std::min(server_cap, asked_bps);
        st.batch_nodes = m_context->config.batch_nodes;
        if (st.bandwidth_bps > 0) {
            const double nodes = double(st.bandwidth_bps) / 8 * 0.020 / 12;
            st.batch_nodes = static_cast<std::uint32_t>(
                std::clamp(nodes, 32.0, double(m_context->config.batch_nodes)));
        }
    }

    static double stop_rate_of(double asked) {
        return asked > 0 ? asked : std::numeric_limits<double>::infinity();
    }

    void on(const proto::Open& open) {
        if (!require_hello()) return;
        if (m_stream) return fail(proto::ErrorCode::unexpected_message, "Open sent twice");
        if (const auto why = invalid_name_reason(open.dataset)) {
            return fail(proto::ErrorCode::invalid_name, "data set '" + open.dataset + "': " + *why);
        }
        if (const auto map = m_context->maps.find(open.dataset); map != m_context->maps.end()) {
            return open_map(open, map->second);
        }
        const auto it = m_context->volumes.find(open.dataset);
        if (it == m_context->volumes.end()) {
            return fail(proto::ErrorCode::unknown_dataset,
                        "no data set named '" + open.dataset + "' (ListDatasets lists them)");
        }
        const ServedVolume& volume = *it->second;
        const WaveletHeader& header = volume.header();
        const auto fovea = fovea_point(open.fovea, header);
        if (!fovea) return;

        Stream stream;
        stream.dataset = open.dataset;
        stream.volume = it->second;
        stream.quantization_step = open.quantization_step;
        set_pace(stream, open.bandwidth_bps);
        stream.scheduler.emplace(volume_level_grid(header.layout), *fovea,
                                 stop_rate_of(open.stop_rate));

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
        opened.total_nodes = volume.total_nodes();
        if (volume.coefficient_type() == proto::CoefficientType::f32) {
            opened.approximation = proto::encode_coefficients<float>(volume.approximation<float>(),
                                                                     m_context->config.zstd_level);
        } else {
            opened.approximation = proto::encode_coefficients<std::int32_t>(
                volume.approximation<std::int32_t>(), m_context->config.zstd_level);
        }
        m_stream = std::move(stream);
        log("session " + std::to_string(m_id) + " (" + m_client + ") opened " + open.dataset +
            " at fovea " + std::to_string(int((*fovea)[0])) + "," +
            std::to_string(int((*fovea)[1])) + "," + std::to_string(int((*fovea)[2])) +
            (m_stream->bandwidth_bps
                 ? ", capped at " + std::to_string(m_stream->bandwidth_bps) + " bit/s"
                 : ""));
        send(opened);
    }

    std::optional<FoveaPoint<2>> map_fovea(const proto::FoveaSpec& spec, const ServedMap& map) {
        const double lon = spec.value[0], lat = spec.value[1];
        if (spec.kind != proto::FoveaKind::lon_lat || lon < -180 || lon > 180 || lat < -90 ||
            lat > 90) {
            fail(proto::ErrorCode::bad_fovea,
                 "a map's fovea is a longitude and latitude in degrees");
            return std::nullopt;
        }
        return map.fovea_point({lon, lat});
    }

    void open_map(const proto::Open& open, const std::shared_ptr<const ServedMap>& map) {
        const auto fovea = map_fovea(open.fovea, *map);
        if (!fovea) return;
        Stream stream;
        stream.dataset = open.dataset;
        stream.map = map;
        set_pace(stream, open.bandwidth_bps);
        stream.tiles.emplace(map->level_grid(), *fovea, stop_rate_of(open.stop_rate));
        m_stream = std::move(stream);
        log("session " + std::to_string(m_id) + " (" + m_client + ") opened map " + open.dataset +
            " at " + std::to_string(open.fovea.value[0]) + "," +
            std::to_string(open.fovea.value[1]));
        send(map->opened());
    }

    void on(const proto::SetFovea& set) {
        if (!require_stream("SetFovea")) return;
        if (m_stream->map) {
            const auto fovea = map_fovea(set.fovea, *m_stream->map);
            if (!fovea) return;
            m_stream->tiles->set_fovea(*fovea);
            m_stream->done_sent = false;
            ++m_figures.fovea_moves;
            m_wake.cancel();
            return;
        }
        const auto fovea = fovea_point(set.fovea, m_stream->volume->header());
        if (!fovea) return;
        m_stream->scheduler->set_fovea(*fovea);
        m_stream->done_sent = false;
        ++m_figures.fovea_moves;
        m_wake.cancel();
    }

    void on(const proto::SetLimits& limits) {
        if (!require_stream("SetLimits")) return;
        Stream& st = *m_stream;
        set_pace(st, limits.bandwidth_bps);
        const double stop = stop_rate_of(limits.stop_rate);
        if (st.map) {
            st.tiles->set_stop_rate(stop);
        } else {
            st.scheduler->set_stop_rate(stop);
        }
        st.done_sent = false;
        m_wake.cancel();
    }

    void on(const proto::Pause&) {
        if (!require_stream("Pause")) return;
        m_stream->paused = true;
    }

    void on(const proto::Resume&) {
        if (!require_stream("Resume")) return;
        m_stream->paused = false;
        m_wake.cancel();
    }

    void on(const proto::Close&) {
        m_closing = true;  // flush what is queued, then close
        m_wake.cancel();
    }

    void on(const proto::Error& error) {
        log("session " + std::to_string(m_id) + ": the client reports error " +
            std::to_string(static_cast<int>(error.code)) + ": " + error.sentence);
        m_closing = true;
        m_wake.cancel();
    }

    bool streaming() {
        return m_stream && !m_stream->paused && !m_closing &&
               (!m_stream->done() || !m_stream->done_sent);
    }

    // The next NodeBatch frame, or Done once everything below the stop rate is out.
    std::vector<std::uint8_t> next_stream_frame() {
        Stream& s = *m_stream;
        std::vector<std::uint8_t> frame;
        if (s.done()) {
            s.done_sent = true;
            const std::uint64_t sent = s.map ? m_figures.nodes : s.scheduler->sent_count();
            proto::append_message(frame, proto::Done{sent, std::uint32_t(s.complete_rate())});
            return frame;
        }
        if (s.map) return next_tile_frame();
        m_batch.clear();
        const auto shell = static_cast<std::uint32_t>(s.scheduler->current_shell());
        s.scheduler->next(m_batch, s.batch_nodes);
        m_keys.resize(m_batch.size());
        proto::NodeBatch batch;
        batch.shell = shell;
        batch.node_count = static_cast<std::uint32_t>(m_batch.size());
        batch.encoding = s.quantization_step > 0 ? proto::BatchEncoding::quantized
                                                 : proto::BatchEncoding::lossless;
        batch.quantization_step = s.quantization_step;
        auto gather = [&]<class C>(std::vector<C>& coefficients) {
            coefficients.resize(7 * m_batch.size());
            const WaveletLayout& layout = s.volume->header().layout;
            for (std::size_t i = 0; i < m_batch.size(); ++i) {
                const auto& n = m_batch[i];
                m_keys[i] = NodeKey{n.level, n.position};
                const C* src = s.volume->details<C>(n.level).data() +
                               7 * layout.node_index(n.level, n.position);
                std::copy(src, src + 7, coefficients.begin() + 7 * i);
            }
            batch.payload = proto::encode_node_block<C>(m_keys, coefficients, s.quantization_step,
                                                        m_context->config.zstd_level);
        };
        if (s.volume->coefficient_type() == proto::CoefficientType::f32) {
            gather(m_float_coefficients);
        } else {
            gather(m_int_coefficients);
        }
        batch.complete_rate = static_cast<std::uint32_t>(s.scheduler->complete_rate());
        proto::append_message(frame, batch);
        m_figures.nodes += m_batch.size();
        m_figures.coefficient_bytes += 4 * 7 * m_batch.size();
        ++m_figures.batches;
        return frame;
    }

    // The next TileBatch: tiles in foveal order, the empty ones skipped.
    std::vector<std::uint8_t> next_tile_frame() {
        Stream& s = *m_stream;
        const auto shell = static_cast<std::uint32_t>(s.tiles->current_shell());
        std::vector<proto::TileContent> tiles;
        std::vector<ScheduledNode<2>> scheduled;
        while (tiles.size() < m_context->config.batch_tiles && !s.tiles->done()) {
            scheduled.clear();
            s.tiles->next(scheduled, m_context->config.batch_tiles - tiles.size());
            for (const auto& n : scheduled) {
                if (const auto* t = s.map->tile({n.level, n.position[0], n.position[1]})) {
                    tiles.push_back(*t);
                }
            }
        }
        std::vector<std::uint8_t> frame;
        if (tiles.empty()) {
            // Only empty tiles were left: the stream is complete.
            s.done_sent = true;
            proto::append_message(frame,
                                  proto::Done{m_figures.nodes, std::uint32_t(s.complete_rate())});
            return frame;
        }
        proto::TileBatch batch;
        batch.shell = shell;
        batch.tile_count = static_cast<std::uint32_t>(tiles.size());
        batch.payload = proto::encode_tiles(tiles, m_context->config.zstd_level);
        batch.complete_rate = static_cast<std::uint32_t>(s.tiles->complete_rate());
        proto::append_message(frame, batch);
        m_figures.nodes += tiles.size();
        ++m_figures.batches;
        return frame;
    }

    // Token bucket: waits until `bytes` fit the session's cap.
    awaitable<void> pace(std::size_t bytes) {
        Stream& s = *m_stream;
        if (s.bandwidth_bps == 0) co_return;
        const double rate = double(s.bandwidth_bps) / 8;  // bytes/s
        const double capacity = std::max(double(bytes), rate * 0.05);
        auto refill = [&] {
            const auto now = Clock::now();
            s.tokens =
                std::min(capacity,
                         s.tokens + rate * std::chrono::duration<double>(now - s.refilled).count());
            s.refilled = now;
        };
        refill();
        if (s.tokens < double(bytes)) {
            const auto wait = std::chrono::duration<double>((double(bytes) - s.tokens) / rate);
            m_pace.expires_after(std::chrono::duration_cast<Clock::duration>(wait));
            boost::system::error_code ec;
            co_await m_pace.async_wait(asio::redirect_error(use_awaitable, ec));
            refill();
        }
        s.tokens -= double(bytes);
    }

    awaitable<void> write(const std::vector<std::uint8_t>& frame) {
        m_write_started = Clock::now();
        co_await asio::async_write(m_socket, asio::buffer(frame), use_awaitable);
        m_write_started.reset();
        m_figures.wire_bytes += frame.size();
    }

    awaitable<void> writer() {
        try {
            while (!m_closed) {
                if (!m_control.empty()) {
                    const std::vector<std::uint8_t> frame = std::move(m_control.front());
                    m_control.pop_front();
                    co_await write(frame);
                    continue;
                }
                if (m_closing) break;
                if (streaming()) {
                    const std::vector<std::uint8_t> frame = next_stream_frame();
                    co_await pace(frame.size());
                    if (m_closed) break;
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
        const auto& config = m_context->config;
        const auto tick = std::max<Clock::duration>(
            std::chrono::milliseconds(20),
            std::min({config.hello_timeout, config.idle_timeout, config.stall_timeout}) / 4);
        while (!m_closed) {
            m_watchdog.expires_after(tick);
            boost::system::error_code ec;
            co_await m_watchdog.async_wait(asio::redirect_error(use_awaitable, ec));
            if (m_closed) break;
            const auto now = Clock::now();
            if (m_write_started && now - *m_write_started > config.stall_timeout) {
                log("session " + std::to_string(m_id) +
                    ": the client stopped reading (stall timeout); closing");
                close_now();
                break;
            }
            if (!m_hello && now - m_started > config.hello_timeout) {
                fail(proto::ErrorCode::timeout, "no Hello within the hello timeout");
                continue;
            }
            if (!m_write_started && !streaming() && m_control.empty() &&
                now - m_last_read > config.idle_timeout) {
                fail(proto::ErrorCode::timeout, "idle for longer than the idle timeout");
            }
        }
    }

    tcp::socket m_socket;
    std::shared_ptr<ServerContext> m_context;
    std::shared_ptr<SessionRegistry> m_registry;
    asio::steady_timer m_wake, m_pace, m_watchdog;
    proto::FrameDecoder m_decoder;
    std::uint64_t m_id;
    std::string m_peer;
    std::string m_client;
    Clock::time_point m_started, m_last_read;
    std::optional<Clock::time_point> m_write_started;
    std::deque<std::vector<std::uint8_t>> m_control;
    std::optional<Stream> m_stream;
    bool m_hello = false;
    bool m_closing = false;
    bool m_closed = false;
    bool m_counted = false;
    SessionFigures m_figures;
    // Scratch reused by every batch.
    std::vector<ScheduledNode<3>> m_batch;
    std::vector<NodeKey> m_keys;
    std::vector<std::int32_t> m_int_coefficients;
    std::vector<float> m_float_coefficients;
};

}  // namespace

void start_session(tcp::socket socket, std::shared_ptr<ServerContext> context,
                   std::shared_ptr<SessionRegistry> registry) {
    auto session = std::make_shared<Session>(std::move(socket), std::move(context), registry);
    registry->add(session);
    session->start();
}

}  // namespace fovea::server
