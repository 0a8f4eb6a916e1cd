//! Geometry: exact (filtered) predicates and the 3-D regular (weighted Delaunay) triangulation
//! of the spheres plus the six walls (thesis §3.1, figs. 3.7–3.9).
//!
//! Vertex numbering (YADE's): 0–5 are the walls x_min, x_max, y_min, y_max, z_min, z_max;
//! sphere k of the packing is vertex 6 + k.

/// Marker for "no neighbour" (a hull facet) in [`Triangulation::neighbors`].
pub const NO_CELL: u32 = u32::MAX;
/// Number of wall vertices; sphere k is vertex `WALLS + k`.
pub const WALLS: u32 = 6;

/// The finite cells of the regular triangulation of spheres + walls.
///
/// Contract used by `network`: every cell lists 4 vertex ids, positively oriented
/// (orient3d(v0, v1, v2, v3) > 0 with wall vertices at their fictitious positions);
/// `neighbors[c][i]` is the cell across the facet opposite vertex i (`NO_CELL` on the hull);
/// cells whose 4 vertices are all walls are omitted (their facets then have NO_CELL);
/// `hidden` lists the spheres whose power cell is empty (not vertices of any cell).
#[derive(Debug, Clone, Default)]
pub struct Triangulation {
    pub cells: Vec<[u32; 4]>,
    pub neighbors: Vec<[u32; 4]>,
    pub hidden: Vec<u32>,
}

/// Geometry errors.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    #[error("triangulation failed: {0}")]
    Triangulation(String),
}
