#include "server/session_policy.hpp"

#include <algorithm>
#include <cmath>

namespace fovea::server {

Pacer::Pacer(std::uint64_t bandwidth_bps, Clock::time_point now)
    : m_bps(bandwidth_bps), m_refilled(now) {}

void Pacer::set_rate(std::uint64_t bandwidth_bps, Clock::time_point now) {
    refill(0, now);
    m_bps = bandwidth_bps;
}

void Pacer::refill(std::size_t bytes, Clock::time_point now) {
    if (m_bps == 0) {
        m_refilled = now;
        return;
    }
    const double rate = double(m_bps) / 8;  // bytes/s
    // The burst: 50 ms of the pace, and never less than the frame waiting, or it never goes.
    const double capacity = std::max(double(bytes), rate * 0.05);
    const double dt = std::chrono::duration<double>(now - m_refilled).count();
    if (dt > 0) m_tokens = std::min(capacity, m_tokens + rate * dt);
    m_refilled = std::max(m_refilled, now);
}

Clock::duration Pacer::delay(std::size_t bytes, Clock::time_point now) {
    if (m_bps == 0) return Clock::duration::zero();
    refill(bytes, now);
    if (m_tokens >= double(bytes)) return Clock::duration::zero();
    const double rate = double(m_bps) / 8;
    const std::chrono::duration<double> wait((double(bytes) - m_tokens) / rate);
    // Rounded up, so waking after the delay always finds the tokens there.
    return std::chrono::ceil<Clock::duration>(wait);
}

void Pacer::consume(std::size_t bytes, Clock::time_point now) {
    if (m_bps == 0) return;
    refill(bytes, now);
    m_tokens -= double(bytes);
}

std::uint32_t batch_nodes_for(std::uint64_t bandwidth_bps, std::uint32_t max_nodes) {
    if (bandwidth_bps == 0) return max_nodes;
    const double nodes = double(bandwidth_bps) / 8 * 0.020 / 12;
    return static_cast<std::uint32_t>(
        std::clamp(nodes, std::min(32.0, double(max_nodes)), double(max_nodes)));
}

std::optional<std::uint64_t> session_pace(std::uint64_t server_cap_bps, std::uint64_t asked_bps,
                                          std::uint64_t min_bps) {
    if (asked_bps != 0 && asked_bps < min_bps) return std::nullopt;
    if (server_cap_bps == 0) return asked_bps;
    if (asked_bps == 0) return server_cap_bps;
    return std::min(server_cap_bps, asked_bps);
}

bool ControlQueue::push(std::vector<std::uint8_t> frame) {
    if (m_bytes + frame.size() > m_limits.control_hard_bytes) return false;
    push_final(std::move(frame));
    return true;
}

void ControlQueue::push_final(std::vector<std::uint8_t> frame) {
    m_bytes += frame.size();
    m_peak = std::max(m_peak, m_bytes);
    m_frames.push_back(std::move(frame));
}

std::vector<std::uint8_t> ControlQueue::pop() {
    std::vector<std::uint8_t> frame = std::move(m_frames.front());
    m_frames.pop_front();
    m_bytes -= frame.size();
    return frame;
}

void ControlQueue::release() {
    // A deque keeps its blocks after clear(); swapping with an empty one hands them back.
    std::deque<std::vector<std::uint8_t>>().swap(m_frames);
    m_bytes = 0;
}

SessionClock::SessionClock(const SessionLimits& limits, Clock::time_point now)
    : m_limits(limits), m_started(now), m_last_frame(now), m_last_written(now) {}

void SessionClock::on_bytes(Clock::time_point now, bool partial) {
    if (!partial) {
        m_frame_started.reset();
    } else if (!m_frame_started) {
        m_frame_started = now;
    }
}

void SessionClock::on_frame(Clock::time_point now) {
    m_last_frame = now;
    m_frame_started.reset();
}

Deadline SessionClock::check(Clock::time_point now, bool busy) {
    if (busy && !m_was_busy) m_last_written = now;
    m_was_busy = busy;
    if (busy && now - m_last_written > m_limits.stall_timeout) return Deadline::stall;
    if (!m_hello && now - m_started > m_limits.hello_timeout) return Deadline::hello;
    if (m_frame_started && now - *m_frame_started > m_limits.frame_timeout) {
        return Deadline::frame;
    }
    // Bytes that never make a frame do not keep a session alive: idle counts from the last
    // whole frame.
    if (!busy && now - m_last_frame > m_limits.idle_timeout) return Deadline::idle;
    return Deadline::none;
}

std::chrono::milliseconds AcceptBackoff::on_error() {
    m_next = m_next.count() == 0
                 ? std::chrono::milliseconds(10)
                 : std::min<std::chrono::milliseconds>(m_next * 2, std::chrono::seconds(1));
    return m_next;
}

int AddressCounter::add(const std::string& address) {
    std::lock_guard lock(m_mutex);
    return ++m_counts[address];
}

void AddressCounter::remove(const std::string& address) {
    std::lock_guard lock(m_mutex);
    const auto it = m_counts.find(address);
    if (it == m_counts.end()) return;
    // Erased at zero, so a stream of one-off addresses leaves nothing behind.
    if (--it->second <= 0) m_counts.erase(it);
}

int AddressCounter::count(const std::string& address) {
    std::lock_guard lock(m_mutex);
    const auto it = m_counts.find(address);
    return it == m_counts.end() ? 0 : it->second;
}

}  // namespace fovea::server
