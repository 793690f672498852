#pragma once
// StreamBuilder: what one Open starts — the scheduler, the frames it makes and their pace —
// with no socket in sight (issue 10), so tests count its work directly. SetFovea and
// SetLimits are coalesced: the latest of each applies once, before the next frame is built,
// whatever number came in since.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/foveal/foveal_scheduler.hpp"
#include "proto/node_stream_codec.hpp"
#include "server/served_map.hpp"
#include "server/served_volume.hpp"
#include "server/server.hpp"
#include "server/session_policy.hpp"

namespace fovea::server {

/// A stream's limits as asked by Open or SetLimits, after the session's checks.
struct StreamLimits {
    std::uint64_t bandwidth_bps = 0;  ///< the session's pace (session_pace()); 0 = none
    double stop_rate = 0;             ///< 0 = everything, else finite > 0
};

/// How frames are built: the server's choices.
struct BuildOptions {
    std::uint32_t batch_nodes = 4096;  ///< largest NodeBatch, nodes
    std::uint32_t batch_tiles = 32;    ///< largest TileBatch, tiles
    int zstd_level = 1;
    /// NodeBatches in the modelled encoding (PROTOCOL.md §4.6) where the words are integers
    /// (i32 streams, and quantized f32 ones); else per-batch zstd blocks (§4.1).
    bool modelled = false;
};

class StreamBuilder {
  public:
    /// A volume stream; `fovea` in voxel units (FovealScheduler).
    StreamBuilder(std::string dataset, std::shared_ptr<const ServedVolume> volume,
                  const common::FoveaPoint<3>& fovea, const StreamLimits& limits,
                  double quantization_step, const BuildOptions& options, Clock::time_point now);
    /// A map stream; `fovea` in finest-tile units (ServedMap::fovea_point).
    StreamBuilder(std::string dataset, std::shared_ptr<const ServedMap> map,
                  const common::FoveaPoint<2>& fovea, const StreamLimits& limits,
                  const BuildOptions& options, Clock::time_point now);

    /// Asks for a new fovea (volumes: 3 values; maps: the first 2), applied at the next frame.
    void set_fovea(const common::FoveaPoint<3>& fovea) { m_fovea.offer(fovea); }
    /// Asks for new limits, applied at the next frame.
    void set_limits(const StreamLimits& limits) { m_limits.offer(limits); }

    /// True while there is a frame to send: nodes left, a Done not yet sent, or a change asked.
    bool has_frame();
    /// Applies what was asked since the last frame, then builds the next NodeBatch or TileBatch,
    /// or Done once every node below the stop rate is out. Only when has_frame().
    std::vector<std::uint8_t> next_frame(Clock::time_point now);

    Pacer& pacer() { return m_pacer; }
    const std::string& dataset() const { return m_dataset; }
    bool is_map() const { return m_map != nullptr; }
    int complete_rate();
    std::uint32_t batch_nodes() const { return m_batch_nodes; }
    /// Nodes (tiles) sent, batches, coefficient bytes, fovea moves asked and applied.
    SessionFigures figures() const;
    std::uint64_t limits_received() const { return m_limits.received(); }
    std::uint64_t limits_applied() const { return m_limits.applied(); }
    /// The scheduler's work so far (FovealScheduler::work_count()).
    std::uint64_t scheduler_work() const;

  private:
    void apply_pending(Clock::time_point now);
    void set_pace(std::uint64_t bandwidth_bps, Clock::time_point now);
    bool done();
    std::vector<std::uint8_t> next_node_frame();
    std::vector<std::uint8_t> next_tile_frame();
    std::vector<std::uint8_t> done_frame();

    std::string m_dataset;
    std::shared_ptr<const ServedVolume> m_volume;  // a volume stream, or
    std::shared_ptr<const ServedMap> m_map;        // a map stream
    std::optional<common::FovealScheduler<3>> m_scheduler;
    std::optional<common::FovealScheduler<2>> m_tiles;
    BuildOptions m_options;
    double m_quantization_step = 0;
    std::optional<proto::NodeStreamEncoder> m_encoder;  // the modelled encoding's stream state
    std::uint32_t m_batch_nodes = 0;
    Pacer m_pacer;
    Coalesced<common::FoveaPoint<3>> m_fovea;
    Coalesced<StreamLimits> m_limits;
    bool m_done_sent = false;
    SessionFigures m_figures;
    // Scratch reused by every batch.
    std::vector<common::ScheduledNode<3>> m_batch;
    std::vector<common::NodeKey> m_keys;
    std::vector<std::int32_t> m_int_coefficients;
    std::vector<float> m_float_coefficients;
};

}  // namespace fovea::server
