#pragma once
// MapData: vector maps as fovea reads them (DESIGN.md §5, issue 5) — TopoJSON's model, so a
// border shared by two regions is one arc, stored once, referenced by both.
//
//   arcs[i]        a polyline of lon/lat points (degrees, WGS84), ≥ 2 points
//   ArcRef         an arc index and a direction (TopoJSON's ~i: reversed)
//   Feature        a layer name (TopoJSON object / GeoJSON file), an id, string properties,
//                  and either polygons (rings of ArcRefs, each ring closed) or lines
//
// GeoJSON (RFC 7946) input has no shared arcs: every ring and line becomes its own arc.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace fovea::common::geo {

/// Longitude and latitude in degrees (WGS84): lon in [−180, 180], lat in [−90, 90].
struct LonLat {
    double lon = 0;
    double lat = 0;
    bool operator==(const LonLat&) const = default;
};

struct ArcRef {
    std::uint32_t arc = 0;
    bool reversed = false;
    bool operator==(const ArcRef&) const = default;
};

/// A closed ring: the arcs, walked in order (each reversed when asked), end where they start.
struct Ring {
    std::vector<ArcRef> arcs;
};

/// The first ring is the outer boundary, the others are holes.
struct Polygon {
    std::vector<Ring> rings;
};

struct Feature {
    std::string layer;  ///< TopoJSON object name, or the GeoJSON file's stem
    std::string id;     ///< the feature's "id" as text ("" when absent)
    std::map<std::string, std::string> properties;  ///< values as text (numbers printed)
    std::vector<Polygon> polygons;                  ///< for Polygon / MultiPolygon
    std::vector<std::vector<ArcRef>> lines;         ///< for LineString / MultiLineString
};

struct MapData {
    std::vector<std::vector<LonLat>> arcs;
    std::vector<Feature> features;
    std::vector<std::string> layers;  ///< in file order
    /// Repairs made while reading, each naming the file and feature (see read_topojson).
    std::vector<std::string> warnings;
    /// The points of arc reference `r`, in walking order.
    std::vector<LonLat> points(const ArcRef& r) const;
    /// The closed point sequence of a ring (first point repeated at the end).
    std::vector<LonLat> ring_points(const Ring& ring) const;
};

/// Reads TopoJSON (with or without a quantisation "transform"; arcs delta-coded when
/// quantised). Throws common::FormatError naming the file and the object/feature/field:
/// broken JSON, an arc index out of range, a ring that is not closed, coordinates outside
/// lon/lat range, unknown geometry types. One repair: a ring of a quantised file whose end is
/// one quantisation step from its start (us-atlas 3.0.1 has two) is closed with the one-step
/// arc that joins them, or a new one, and a line is added to MapData::warnings.
MapData read_topojson(const std::filesystem::path& path);
/// Reads GeoJSON (FeatureCollection, Feature or bare geometry). Same errors.
MapData read_geojson(const std::filesystem::path& path);
/// TopoJSON when the file's top-level "type" is "Topology", else GeoJSON.
MapData read_map(const std::filesystem::path& path);
/// True for .json, .geojson and .topojson files whose top-level "type" is Topology,
/// FeatureCollection, Feature or a geometry type (reads the file).
bool looks_like_map(const std::filesystem::path& path);

}  // namespace fovea::common::geo
