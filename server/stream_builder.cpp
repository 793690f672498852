#include "server/stream_builder.hpp"

#include <limits>

#include "common/foveal/fovea.hpp"
#include "proto/node_codec.hpp"

namespace fovea::server {

using namespace fovea::common;

namespace {

double stop_rate_of(double asked) {
    return asked > 0 ? asked : std::numeric_limits<double>::infinity();
}

}  // namespace

StreamBuilder::StreamBuilder(std::string dataset, std::shared_ptr<const ServedVolume> volume,
                             const FoveaPoint<3>& fovea, const StreamLimits& limits,
                             double quantization_step, const BuildOptions& options,
                             Clock::time_point now)
    : m_dataset(std::move(dataset)),
      m_volume(std::move(volume)),
      m_options(options),
      m_quantization_step(quantization_step),
      m_pacer(0, now) {
    set_pace(limits.bandwidth_bps, now);
    m_scheduler.emplace(volume_level_grid(m_volume->header().layout), fovea,
                        stop_rate_of(limits.stop_rate));
    // An f32 stream's lossless words are IEEE bits, which the models do not take (§4.6).
    const bool integer_words =
        m_volume->coefficient_type() == proto::CoefficientType::i32 || quantization_step > 0;
    const int levels = m_volume->header().layout.levels();
    if (options.modelled && integer_words && levels > 0) {
        m_encoder.emplace(levels, options.zstd_level);
    }
}

StreamBuilder::StreamBuilder(std::string dataset, std::shared_ptr<const ServedMap> map,
                             const FoveaPoint<2>& fovea, const StreamLimits& limits,
                             const BuildOptions& options, Clock::time_point now)
    : m_dataset(std::move(dataset)), m_map(std::move(map)), m_options(options), m_pacer(0, now) {
    set_pace(limits.bandwidth_bps, now);
    m_tiles.emplace(m_map->level_grid(), fovea, stop_rate_of(limits.stop_rate));
}

void StreamBuilder::set_pace(std::uint64_t bandwidth_bps, Clock::time_point now) {
    m_pacer.set_rate(bandwidth_bps, now);
    m_batch_nodes = batch_nodes_for(bandwidth_bps, m_options.batch_nodes);
}

std::uint64_t StreamBuilder::scheduler_work() const {
    return m_map ? m_tiles->work_count() : m_scheduler->work_count();
}

bool StreamBuilder::done() { return m_map ? m_tiles->done() : m_scheduler->done(); }

int StreamBuilder::complete_rate() {
    return m_map ? m_tiles->complete_rate() : m_scheduler->complete_rate();
}

bool StreamBuilder::has_frame() {
    return m_fovea.pending() || m_limits.pending() || !m_done_sent || !done();
}

void StreamBuilder::apply_pending(Clock::time_point now) {
    if (const auto limits = m_limits.take()) {
        set_pace(limits->bandwidth_bps, now);
        const double stop = stop_rate_of(limits->stop_rate);
        if (m_map) {
            m_tiles->set_stop_rate(stop);
        } else {
            m_scheduler->set_stop_rate(stop);
        }
        m_done_sent = false;
    }
    if (const auto fovea = m_fovea.take()) {
        if (m_map) {
            m_tiles->set_fovea({(*fovea)[0], (*fovea)[1]});
        } else {
            m_scheduler->set_fovea(*fovea);
        }
        m_done_sent = false;
    }
}

SessionFigures StreamBuilder::figures() const {
    SessionFigures f = m_figures;
    f.fovea_moves = m_fovea.received();
    f.fovea_applied = m_fovea.applied();
    return f;
}

std::vector<std::uint8_t> StreamBuilder::next_frame(Clock::time_point now) {
    apply_pending(now);
    if (done()) return done_frame();
    return m_map ? next_tile_frame() : next_node_frame();
}

std::vector<std::uint8_t> StreamBuilder::done_frame() {
    m_done_sent = true;
    const std::uint64_t sent = m_map ? m_figures.nodes : m_scheduler->sent_count();
    std::vector<std::uint8_t> frame;
    proto::append_message(frame, proto::Done{sent, std::uint32_t(complete_rate())});
    return frame;
}

std::vector<std::uint8_t> StreamBuilder::next_node_frame() {
    m_batch.clear();
    const auto shell = static_cast<std::uint32_t>(m_scheduler->current_shell());
    m_scheduler->next(m_batch, m_batch_nodes);
    m_keys.resize(m_batch.size());
    proto::NodeBatch batch;
    batch.shell = shell;
    batch.node_count = static_cast<std::uint32_t>(m_batch.size());
    const bool quantized = m_quantization_step > 0;
    if (m_encoder) {
        batch.encoding = quantized ? proto::BatchEncoding::modelled_quantized
                                   : proto::BatchEncoding::modelled;
    } else {
        batch.encoding = quantized ? proto::BatchEncoding::quantized : proto::BatchEncoding::lossless;
    }
    batch.quantization_step = m_quantization_step;
    auto gather = [&]<class C>(std::vector<C>& coefficients) {
        coefficients.resize(7 * m_batch.size());
        const WaveletLayout& layout = m_volume->header().layout;
        for (std::size_t i = 0; i < m_batch.size(); ++i) {
            const auto& n = m_batch[i];
            m_keys[i] = NodeKey{n.level, n.position};
            const C* src =
                m_volume->details<C>(n.level).data() + 7 * layout.node_index(n.level, n.position);
            std::copy(src, src + 7, coefficients.begin() + 7 * i);
        }
        if (m_encoder) {
            batch.payload = m_encoder->encode<C>(m_keys, coefficients, m_quantization_step);
        } else {
            batch.payload = proto::encode_node_block<C>(m_keys, coefficients, m_quantization_step,
                                                        m_options.zstd_level);
        }
    };
    if (m_volume->coefficient_type() == proto::CoefficientType::f32) {
        gather(m_float_coefficients);
    } else {
        gather(m_int_coefficients);
    }
    batch.complete_rate = static_cast<std::uint32_t>(m_scheduler->complete_rate());
    std::vector<std::uint8_t> frame;
    proto::append_message(frame, batch);
    m_figures.nodes += m_batch.size();
    m_figures.coefficient_bytes += 4 * 7 * m_batch.size();
    ++m_figures.batches;
    return frame;
}

std::vector<std::uint8_t> StreamBuilder::next_tile_frame() {
    const auto shell = static_cast<std::uint32_t>(m_tiles->current_shell());
    std::vector<proto::TileContent> tiles;
    std::vector<ScheduledNode<2>> scheduled;
    while (tiles.size() < m_options.batch_tiles && !m_tiles->done()) {
        scheduled.clear();
        m_tiles->next(scheduled, m_options.batch_tiles - tiles.size());
        for (const auto& n : scheduled) {
            if (const auto* t = m_map->tile({n.level, n.position[0], n.position[1]})) {
                tiles.push_back(*t);
            }
        }
    }
    // Only empty tiles were left: the stream is complete.
    if (tiles.empty()) return done_frame();
    proto::TileBatch batch;
    batch.shell = shell;
    batch.tile_count = static_cast<std::uint32_t>(tiles.size());
    batch.payload = proto::encode_tiles(tiles, m_options.zstd_level);
    batch.complete_rate = static_cast<std::uint32_t>(m_tiles->complete_rate());
    std::vector<std::uint8_t> frame;
    proto::append_message(frame, batch);
    m_figures.nodes += tiles.size();
    ++m_figures.batches;
    return frame;
}

}  // namespace fovea::server
