#include "client/store/coefficient_store.hpp"

#include <cmath>
#include <type_traits>
#include <utility>

#include "common/util/errors.hpp"
#include "proto/node_codec.hpp"

namespace fovea::client {

using namespace fovea::common;

namespace {

/// The sample range of an integer source type (PROTOCOL.md §3.4 type 0..2).
std::pair<std::int64_t, std::int64_t> sample_range(ScalarType t) {
    switch (t) {
        case ScalarType::u8:
            return {0, 255};
        case ScalarType::u16:
            return {0, 65535};
        case ScalarType::i16:
            return {-32768, 32767};
        default:
            break;
    }
    FOVEA_CHECK(false);
    return {0, 0};
}

/// Largest |detail| an i32 stream of that source can carry (PROTOCOL.md §7.1): each of the
/// three lifting passes at most doubles the spread of a high band, the first takes it to R.
/// Beyond it a hostile stream could drive the octree's integer lifting past int32.
double detail_bound(ScalarType t, double quantization_step) {
    const auto [lo, hi] = sample_range(t);
    return 4.0 * double(hi - lo) + (quantization_step > 0 ? quantization_step / 2 + 0.5 : 0);
}

}  // namespace

void CoefficientStore::open(const proto::Opened& opened) {
    WaveletLayout layout;
    try {
        layout = WaveletLayout(opened.dims, opened.levels);
    } catch (const std::exception& e) {
        throw FormatError(std::string("Opened: ") + e.what());
    }
    if (layout.padded() != opened.padded) {
        throw FormatError("Opened.padded does not match dims and levels");
    }
    const bool float_coefficients = opened.coefficients == proto::CoefficientType::f32;
    if (float_coefficients != (opened.type == ScalarType::f32)) {
        throw FormatError("Opened.coefficients does not match the scalar type");
    }
    // The camera measures lengths through the affine, the index-axis renderers through the
    // spacing: a file whose pixdim disagrees with its sform would make on- and off-axis views
    // disagree, so the client's spacing is the length of each of the affine's columns.
    Vec3 spacing = opened.spacing;
    for (int i = 0; i < 3; ++i) {
        const double n = std::hypot(opened.affine[i], opened.affine[4 + i], opened.affine[8 + i]);
        if (n > 0 && std::isfinite(n)) spacing[i] = n;
    }
    m_header = WaveletHeader{layout, opened.type, spacing, Affine{opened.affine}};
    m_coefficients = opened.coefficients;
    const auto cells = static_cast<std::size_t>(voxel_count(layout.approximation_dims()));
    auto decode = [&]<class C>(Held<C>& held) {
        std::string why;
        if (proto::decode_coefficients<C>(opened.approximation, cells, held.approximation, &why) !=
            proto::DecodeStatus::ok) {
            throw FormatError("Opened.approximation: " + why);
        }
        if constexpr (std::is_same_v<C, std::int32_t>) {
            const auto [lo, hi] = sample_range(opened.type);
            for (std::size_t i = 0; i < held.approximation.size(); ++i) {
                const C v = held.approximation[i];
                if (v < lo || v > hi) {
                    throw FormatError("Opened.approximation: cell " + std::to_string(i) + " is " +
                                      std::to_string(v) + ", outside the " +
                                      std::string(to_string(opened.type)) + " range [" +
                                      std::to_string(lo) + ", " + std::to_string(hi) + "]");
                }
            }
        }
        held.octree = SuperVoxelOctree<C>(m_header, held.approximation);
    };
    if (float_coefficients) {
        Held<float> held;
        decode(held);
        m_held = std::move(held);
    } else {
        Held<std::int32_t> held;
        decode(held);
        m_held = std::move(held);
    }
    m_opened = opened;
    m_opened.approximation.clear();
    m_complete_rate = 0;
    m_stream.reset();
    m_open = true;
}

std::size_t CoefficientStore::apply(const proto::NodeBatch& batch) {
    if (!m_open) throw FormatError("NodeBatch before Opened");
    return std::visit(
        [&](auto& held) -> std::size_t {
            using C = typename std::decay_t<decltype(held.approximation)>::value_type;
            proto::NodeBlock<C> block;
            std::string why;
            const proto::DecodeStatus status =
                proto::is_modelled(batch.encoding)
                    ? m_stream.decode<C>(batch.payload, batch.node_count, m_header.layout,
                                         batch.quantization_step, block, &why)
                    : proto::decode_node_block<C>(batch.payload, batch.node_count,
                                                  m_header.layout, batch.quantization_step,
                                                  block, &why);
            if (status != proto::DecodeStatus::ok) {
                throw FormatError("NodeBatch (shell " + std::to_string(batch.shell) + "): " + why);
            }
            if constexpr (std::is_same_v<C, std::int32_t>) {
                const double bound = detail_bound(m_header.type, batch.quantization_step);
                for (std::size_t i = 0; i < block.coefficients.size(); ++i) {
                    const C c = block.coefficients[i];
                    if (std::abs(double(c)) > bound) {
                        throw FormatError("NodeBatch (shell " + std::to_string(batch.shell) +
                                          ").payload: detail " + std::to_string(c) + " of node " +
                                          std::to_string(i / 7) + " is outside +-" +
                                          std::to_string(static_cast<long long>(bound)) +
                                          ", the most a " + std::string(to_string(m_header.type)) +
                                          " source gives");
                    }
                }
            }
            // Blocks list each level's nodes together, coarser levels first, so a parent in the
            // same batch is applied before its children.
            for (std::size_t i = 0; i < block.keys.size(); ++i) {
                std::array<C, details_per_node> d;
                std::copy_n(block.coefficients.begin() + 7 * i, 7, d.begin());
                try {
                    held.octree.apply(block.keys[i], d);
                } catch (const FormatError& e) {
                    throw FormatError("NodeBatch (shell " + std::to_string(batch.shell) +
                                      "): " + e.what());
                }
                if (m_keep_node_set) held.nodes.insert(block.keys[i], d);
            }
            m_complete_rate = std::max(m_complete_rate, batch.complete_rate);
            return block.keys.size();
        },
        m_held);
}

std::size_t CoefficientStore::node_count() const {
    return std::visit([](const auto& held) { return held.octree.node_count(); }, m_held);
}

std::size_t CoefficientStore::octree_bytes() const {
    return std::visit([](const auto& held) { return held.octree.memory_bytes(); }, m_held);
}

Volume CoefficientStore::foveated_volume() const {
    FOVEA_CHECK(m_open);
    return std::visit([&](const auto& held) { return held.octree.rasterize(); }, m_held);
}

}  // namespace fovea::client
