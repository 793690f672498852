#pragma once
// What a session may hold, how fast it sends and when it must give up (issue 10), as plain
// classes with the time passed in, so tests drive them without sockets or sleeping. The Asio
// code in session.cpp only asks these classes and waits.
//
// Thread safety: none, except AddressCounter; a session owns its objects and uses them on
// its strand.

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace fovea::server {

using Clock = std::chrono::steady_clock;

/// The limits of one session; ServerConfig holds the server's values (PROTOCOL.md §7.1).
struct SessionLimits {
    /// Control bytes (Welcome, DatasetList, …) queued unsent above which the session stops
    /// reading from its client until the queue drains.
    std::size_t control_soft_bytes = 256 * 1024;
    /// Control bytes queued above which the session ends with Error(server_busy).
    std::size_t control_hard_bytes = 4 * 1024 * 1024;
    /// Smallest pace a client may ask for, bits/s; Open or SetLimits asking less (but not 0)
    /// is refused with bad_argument.
    std::uint64_t min_bandwidth_bps = 64'000;
    /// Connect → Hello.
    std::chrono::milliseconds hello_timeout{10000};
    /// Nothing received from the client (no whole frame) and nothing to send.
    std::chrono::milliseconds idle_timeout{120000};
    /// With something to send, no byte written for this long (a stalled write, a wait in the
    /// pacing timer, or a control queue the client does not drain).
    std::chrono::milliseconds stall_timeout{30000};
    /// A frame begun must be whole within this long from its first byte.
    std::chrono::milliseconds frame_timeout{10000};
};

/// Token bucket: a pace in bits/s, with a burst of 50 ms of it (at least one frame).
class Pacer {
  public:
    /// `bandwidth_bps` 0: no pace, every frame may go at once.
    explicit Pacer(std::uint64_t bandwidth_bps = 0, Clock::time_point now = {});
    /// Changes the pace, keeping the tokens already earned.
    void set_rate(std::uint64_t bandwidth_bps, Clock::time_point now);
    std::uint64_t rate_bps() const { return m_bps; }
    /// How long until `bytes` may be sent; zero when they may go now.
    Clock::duration delay(std::size_t bytes, Clock::time_point now);
    /// Takes `bytes` from the bucket once they are sent (it may go below zero after a change
    /// of rate; later frames wait for it).
    void consume(std::size_t bytes, Clock::time_point now);
    /// Tokens in the bucket now, bytes.
    double tokens() const { return m_tokens; }

  private:
    void refill(std::size_t bytes, Clock::time_point now);
    std::uint64_t m_bps = 0;
    double m_tokens = 0;
    Clock::time_point m_refilled{};
};

/// Nodes per NodeBatch for a pace: about 20 ms of stream (12 bytes a node on the wire), 32 at
/// least, `max_nodes` at most; `max_nodes` when unpaced.
std::uint32_t batch_nodes_for(std::uint64_t bandwidth_bps, std::uint32_t max_nodes);

/// The pace a session gets from the server's cap and the one asked (0: none asked), or nullopt
/// when the ask is below `min_bps` and so refused.
std::optional<std::uint64_t> session_pace(std::uint64_t server_cap_bps, std::uint64_t asked_bps,
                                          std::uint64_t min_bps);

/// The queue of control frames a session has still to write, counted in bytes.
class ControlQueue {
  public:
    explicit ControlQueue(const SessionLimits& limits) : m_limits(limits) {}
    /// Queues a frame; false (and nothing queued) when it would pass the hard cap.
    bool push(std::vector<std::uint8_t> frame);
    /// Queues a frame whatever the caps say: the Error that ends the session.
    void push_final(std::vector<std::uint8_t> frame);
    bool empty() const { return m_frames.empty(); }
    /// Takes the next frame to write.
    std::vector<std::uint8_t> pop();
    std::size_t bytes() const { return m_bytes; }
    /// True while the reader should stop: more than the soft cap is unsent.
    bool over_soft() const { return m_bytes > m_limits.control_soft_bytes; }
    /// The most bytes ever queued at once.
    std::size_t peak_bytes() const { return m_peak; }
    /// Frees the queue's memory (not just its contents), for a session that is ending.
    void release();

  private:
    SessionLimits m_limits;
    std::deque<std::vector<std::uint8_t>> m_frames;
    std::size_t m_bytes = 0;
    std::size_t m_peak = 0;
};

/// The latest of a kind of request (SetFovea, SetLimits): a new one replaces one not yet
/// applied, so a flood costs one application per batch, not one per message.
template <class T>
class Coalesced {
  public:
    void offer(const T& value) {
        m_pending = value;
        ++m_received;
    }
    /// The value to apply now, once; nullopt when nothing new came.
    std::optional<T> take() {
        std::optional<T> v;
        v.swap(m_pending);
        if (v) ++m_applied;
        return v;
    }
    bool pending() const { return m_pending.has_value(); }
    std::uint64_t received() const { return m_received; }
    std::uint64_t applied() const { return m_applied; }

  private:
    std::optional<T> m_pending;
    std::uint64_t m_received = 0;
    std::uint64_t m_applied = 0;
};

/// Why the watchdog ends a session.
enum class Deadline {
    none,
    hello,  ///< no Hello within hello_timeout: Error(timeout)
    idle,   ///< nothing received, nothing to send: Error(timeout)
    frame,  ///< a frame begun and not finished: Error(timeout)
    stall,  ///< something to send, nothing written: close (an Error cannot get through)
};

/// The session's clocks. The session reports events; check() names the deadline passed.
class SessionClock {
  public:
    SessionClock(const SessionLimits& limits, Clock::time_point now);
    /// Bytes came in; `partial` when the decoder now holds part of a frame.
    void on_bytes(Clock::time_point now, bool partial);
    /// A whole frame came in (and was handled).
    void on_frame(Clock::time_point now);
    void on_hello() { m_hello = true; }
    /// Bytes were written to the socket.
    void on_written(Clock::time_point now) { m_last_written = now; }
    /// `busy`: the session has something to send (a queued frame, an unfinished stream, a write
    /// in progress or a wait in the pacing timer). A session that becomes busy gets a whole
    /// stall_timeout from then.
    Deadline check(Clock::time_point now, bool busy);

  private:
    SessionLimits m_limits;
    Clock::time_point m_started, m_last_frame, m_last_written;
    std::optional<Clock::time_point> m_frame_started;
    bool m_hello = false;
    bool m_was_busy = false;
};

/// Waits between accept() retries after an error (EMFILE, ENFILE, ENOBUFS …): 10 ms doubling
/// up to 1 s, back to none after a success.
class AcceptBackoff {
  public:
    /// The wait before the next accept after a failure.
    std::chrono::milliseconds on_error();
    void on_success() { m_next = {}; }

  private:
    std::chrono::milliseconds m_next{0};
};

/// Sessions per client address, for --max-per-address. One per server (in its context), not
/// global, so servers side by side keep their own. Thread safety: all members lock.
class AddressCounter {
  public:
    /// Counts a session from `address`; returns the count including it.
    int add(const std::string& address);
    void remove(const std::string& address);
    int count(const std::string& address);

  private:
    std::mutex m_mutex;
    std::map<std::string, int> m_counts;
};

}  // namespace fovea::server
