#pragma once
// The thesis's three client steps for maps (Chapter 4, DESIGN.md §5): (1) filter the features
// the task needs, (2) the fisheye — azimuthal equidistant about the fovea, then Sarkar–Brown,
// (3) the line smoothing. This file does steps 1 and 2: it turns a MapData into the
// PlanarMap that the smoothing and the drawing work on.

#include <string>
#include <vector>

#include "client/map/fisheye.hpp"
#include "client/map/planar_map.hpp"
#include "common/geo/map_data.hpp"

namespace fovea::client::map {

/// A feature filter: layers to keep (empty: all) and conditions that must all hold.
/// A condition is `KEY=VALUE`, `KEY^=PREFIX` or `KEY!=VALUE`, KEY `id` or a property name.
struct FeatureFilter {
    std::vector<std::string> layers;
    struct Condition {
        std::string key;
        enum Op { equals, prefix, not_equals } op = equals;
        std::string value;
    };
    std::vector<Condition> conditions;

    /// Parses `--layers a,b` and `--where "id^=09,name=Hartford"`; throws common::UsageError.
    static FeatureFilter parse(const std::string& layers, const std::string& where);
    bool keeps(const common::geo::Feature& f) const;
};

struct ViewFigures {
    std::size_t features = 0;  ///< features kept by the filter
    std::size_t arcs = 0;      ///< distinct arcs they use
    std::size_t regions = 0;   ///< rings wholly inside the circle (area-constrained)
    std::size_t vertices = 0;  ///< after densification
};

/// Steps 1 and 2: every arc of the kept features once, through the fisheye, densified to
/// `max_segment_px` and clipped to the circle; rings whose arcs all lie wholly inside the
/// circle become regions.
PlanarMap fisheye_view(const common::geo::MapData& map, const FeatureFilter& filter,
                       const Fisheye& fisheye, double max_segment_px = 1.0,
                       ViewFigures* figures = nullptr);

}  // namespace fovea::client::map
