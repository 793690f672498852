#pragma once
// Where a volume stream opens when the command line names no fovea, shared by fovea-client
// and fovea-view so that both open at the same voxel: the volume's centre, read from the
// server's catalog (DatasetList) before Open.

#include <optional>
#include <string>

#include "common/wavelet/wavelet_layout.hpp"
#include "proto/wire.hpp"

namespace fovea::client {

/// A voxel as the wire names it (PROTOCOL.md §3.5, kind 0).
inline proto::FoveaSpec voxel_spec(const common::Position3& v) {
    return {proto::FoveaKind::voxel, {double(v[0]), double(v[1]), double(v[2])}};
}

/// The centre voxel (each index halved, rounding down) of the volume `dataset` in `list`;
/// nullopt when the list has no volume of that name, so that the caller's Open lets the
/// server refuse the name with its own sentence (which names the closest names).
inline std::optional<common::Position3> centre_voxel(const proto::DatasetList& list,
                                                     const std::string& dataset) {
    for (const auto& d : list.datasets) {
        if (d.name == dataset && d.kind == proto::DatasetKind::volume) {
            return common::Position3{d.dims[0] / 2, d.dims[1] / 2, d.dims[2] / 2};
        }
    }
    return std::nullopt;
}

}  // namespace fovea::client
