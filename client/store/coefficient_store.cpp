#include "client/store/coefficient_store.hpp"

#include <cmath>

#include "common/util/errors.hpp"
#include "proto/node_codec.hpp"

namespace fovea::client {

using namespace fovea::common;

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
    m_open = true;
}

std::size_t CoefficientStore::apply(const proto::NodeBatch& batch) {
    if (!m_open) throw FormatError("NodeBatch before Opened");
    return std::visit(
        [&](auto& held) -> std::size_t {
            using C = typename std::decay_t<decltype(held.approximation)>::value_type;
            proto::NodeBlock<C> block;
            std::string why;
            if (proto::decode_node_block<C>(batch.payload, batch.node_count, m_header.layout,
                                            batch.quantization_step, block,
                                            &why) != proto::DecodeStatus::ok) {
                throw FormatError("NodeBatch (shell " + std::to_string(batch.shell) + "): " + why);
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
                held.nodes.insert(block.keys[i], d);
            }
            m_complete_rate = std::max(m_complete_rate, batch.complete_rate);
            return block.keys.size();
        },
        m_held);
}

std::size_t CoefficientStore::node_count() const {
    return std::visit([](const auto& held) { return held.nodes.size(); }, m_held);
}

Volume CoefficientStore::foveated_volume() const {
    FOVEA_CHECK(m_open);
    return std::visit([&](const auto& held) { return held.octree.rasterize(); }, m_held);
}

}  // namespace fovea::client
