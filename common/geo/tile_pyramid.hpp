#pragma once
// TilePyramid: a map prepared for foveal streaming (issue 5; thesis Chapter 4).
//
// Coordinates are quantised once, on one integer grid over a square lon/lat extent that
// nests across zooms: zoom z has 2^z × 2^z tiles, a tile of the finest zoom Z is
// `units_per_tile` grid units wide, so every zoom's tile edges fall on grid lines.
//
// Simplification is nested: zoom Z keeps every (quantised) vertex; zoom z keeps a subset of
// zoom z+1's vertices, chosen by Douglas–Peucker per arc (arc end points always kept) with a
// tolerance of about one pixel of a 256-pixel tile at that zoom. Arcs are simplified once, so a
// border shared by two regions is simplified identically for both. A simplification that
// would make two arcs cross, or an arc cross itself, is undone for the arcs involved by
// halving their tolerance until none does. (Crossings the data has itself — arcs that overlap,
// rings folded onto themselves, 21 of them in us-atlas counties-10m — are left as they are.)
//
// Each vertex is sent once, in the tile (at its first zoom) that contains it. A client
// holding some tiles draws each arc through the vertices it has, in arc order: fine near the
// fovea, coarse far away, and seamless, since coarse vertices are a subset of fine ones.

#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "common/foveal/foveal_scheduler.hpp"
#include "common/geo/map_data.hpp"

namespace fovea::common::geo {

/// A vertex on the quantisation grid.
struct GridPoint {
    std::int64_t x = 0;  ///< east, grid units from the extent's west edge
    std::int64_t y = 0;  ///< north, grid units from the extent's south edge
    bool operator==(const GridPoint&) const = default;
};

/// A tile's address: zoom z and tile column x (east), row y (north), each in [0, 2^z).
struct TileKey {
    int zoom = 0;
    std::int64_t x = 0, y = 0;
    auto operator<=>(const TileKey&) const = default;
};

/// The vertices one tile adds to one arc: their indices in the arc (ascending).
struct TileRun {
    std::uint32_t arc = 0;
    std::vector<std::uint32_t> vertices;
};

struct PyramidOptions {
    int zooms = 7;  ///< zoom levels 0..zooms−1
    /// Grid units across a finest-zoom tile, >= 16, with units_per_tile · 2^(zooms−1) below
    /// 2^62 (the exact crossing checks need it; segment_predicates.hpp).
    std::int64_t units_per_tile = 4096;
    double pixels_per_tile = 256;  ///< the tolerance is about one of these pixels
};

class TilePyramid {
  public:
    /// Builds the pyramid of a map. Throws common::FormatError for a map with no arcs.
    static TilePyramid build(const MapData& map, const PyramidOptions& options = {});

    const MapData& map() const { return m_map; }
    int zooms() const { return m_options.zooms; }
    std::int64_t units_per_tile() const { return m_options.units_per_tile; }
    /// Grid units across the whole extent: units_per_tile · 2^(zooms−1).
    std::int64_t extent_units() const { return m_extent_units; }
    /// The square extent: west and south edges and its side, degrees.
    double west() const { return m_west; }
    double south() const { return m_south; }
    double side_deg() const { return m_side_deg; }

    /// Quantised vertices of every arc (all of them: the finest zoom).
    const std::vector<std::vector<GridPoint>>& arcs() const { return m_arcs; }
    /// The coarsest zoom at which each vertex of each arc is kept.
    const std::vector<std::vector<std::uint8_t>>& first_zoom() const { return m_first_zoom; }
    /// The tiles that hold vertices, with their runs.
    const std::map<TileKey, std::vector<TileRun>>& tiles() const { return m_tiles; }
    /// The vertices of an arc kept at zoom z, in order.
    std::vector<GridPoint> arc_at_zoom(std::uint32_t arc, int zoom) const;

    GridPoint quantise(const LonLat& p) const;
    LonLat to_lon_lat(const GridPoint& p) const;
    /// The tile of zoom z containing a grid point.
    TileKey tile_of(const GridPoint& p, int zoom) const;
    /// The scheduler's grids: zoom z has 2^z × 2^z tiles of 2^(Z−1−z) finest tiles each.
    LevelGrid<2> level_grid() const;
    /// A lon/lat fovea in the scheduler's base units (finest-zoom tiles).
    FoveaPoint<2> fovea_point(const LonLat& p) const;

    /// Proper crossings among all arcs kept at zoom z (shared end points do not count):
    /// exact integer segment tests. The build never lets a zoom have more crossings between a
    /// pair of arcs than the finest zoom (the data as quantised) has.
    std::size_t crossings_at_zoom(int zoom) const;

  private:
    MapData m_map;
    PyramidOptions m_options;
    std::int64_t m_extent_units = 0;
    double m_west = 0, m_south = 0, m_side_deg = 1;
    std::vector<std::vector<GridPoint>> m_arcs;
    std::vector<std::vector<std::uint8_t>> m_first_zoom;
    std::map<TileKey, std::vector<TileRun>> m_tiles;
};

/// Proper crossings (not at shared end points) among a set of polylines on the grid, and of
/// each with itself; exact. `arcs` index into `lines`.
std::size_t count_crossings(const std::vector<std::vector<GridPoint>>& lines);

}  // namespace fovea::common::geo
