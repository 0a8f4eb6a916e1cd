//! The pore network of the 2PFV model: pores = finite tetrahedra of the regular triangulation of
//! spheres + walls, throats = their shared facets (BENCHMARKS.md design record §4).
//!
//! * [`build`] / [`build_from_triangulation`]: the network of a packing (thesis §3.1–3.2).
//! * [`msp`]: entry radii (MS-P force balance, inscribed circle; thesis eqs. 3.3–3.10,
//!   appendix eqs. 7.9–7.18).
//! * [`validate()`] and [`NetworkSummary`]: invariants and a printable summary.
//!
//! Walls are planes in every formula (the limit of YADE's fictitious spheres); see
//! `walls.rs`, `cell.rs`, `facet.rs` for the decomposition and its differences from YADE.
//!
//! # Agreement with YADE 2023.02a (tests/network_yade.rs, N400 and N1000 fixtures)
//! * Same tetrahedra (the triangulation uses YADE's huge wall spheres for the topology).
//! * Interior pores: void volume equal to the dump's 9 printed digits (≤ 5e-9 relative).
//! * Interior throats: with [`MspSolver::YadeBisection`] the MS-P radius equals YADE's to the
//!   printed digits; the default [`MspSolver::Brent`] returns the exact root, which differs
//!   from YADE's bisection midpoint by ≤ 0.5e-6·r_max.
//! * Wall pores: ≤ 4e-5 relative. YADE's solid angles use the far wall-sphere centre; ours use
//!   the wall normal (the exact limit). Σ pore total volume = box volume to round-off (the
//!   prism/box formulas tile the box exactly).
//! * Wall throats (inscribed circle): ≤ 8e-4 relative. YADE's Apollonius formula with a
//!   sphere of radius 50000·L_y cancels terms of order R_f² down to r²: its result changes by
//!   up to 8.5e-4 relative with the mere order of the three vertices. Our plane formula is
//!   exact; the test asserts the deviation stays within that round-off spread.
//! * Solid angles use the atan2 form (valid beyond π; `vec3::angle`); YADE's |2 atan(·)|
//!   folds angles > π.
//! * Cells with two walls on the same axis (a sample one grain thick) get volume 0, and a
//!   cell touching both y walls is classed NW reservoir (YADE assigns `boundingCells[3]` last).

mod build;
pub mod cell;
mod checked;
pub mod csv;
pub mod facet;
pub mod hygiene;
pub mod msp;
pub mod orient;
pub mod power_cells;
mod summary;
mod validate;
pub(crate) mod vec3;
pub mod walls;

pub use build::{build, build_from_triangulation, classify, wall_box, FACET_VERTICES};
pub use checked::{build_checked, check_built};
pub use msp::MspSolver;
pub use summary::NetworkSummary;
pub use validate::{validate, violations};

/// Network errors.
#[derive(Debug, thiserror::Error)]
pub enum NetworkError {
    #[error(transparent)]
    Geometry(#[from] crate::geometry::GeometryError),
    #[error("invalid packing: {0}")]
    Packing(String),
    #[error("invalid triangulation: {0}")]
    Triangulation(String),
    #[error("network invariants violated ({} problems), first: {}", .0.len(), .0.first().map(String::as_str).unwrap_or(""))]
    Invalid(Vec<String>),
    /// A sphere crosses a wall by more than the tolerance (an input error; [`hygiene`]).
    #[error("sphere {sphere} (0-based) crosses the {wall} wall by {fraction:.4} of its radius (limit {limit})")]
    WallCrossing {
        sphere: usize,
        wall: &'static str,
        fraction: f64,
        limit: f64,
    },
    /// A pore whose sphere sectors exceed its tetrahedron ([`hygiene`]).
    #[error("pore {pore} has a negative void volume {volume:e} m³ (vertices {vertices:?}; ids ≥ 6 are spheres 0.. + 6): the sphere sectors exceed the tetrahedron (strongly overlapping spheres, or a flat cell of a loose packing)")]
    NegativeVoidVolume {
        pore: usize,
        volume: f64,
        vertices: [u32; 4],
    },
}

/// Pore class (thesis §3.2.2; YADE `Pcondition`/`isFictious`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum PoreClass {
    /// No wall vertex.
    Interior = 0,
    /// At least one lateral wall vertex (x or z walls), no y wall.
    Side = 1,
    /// Touches the y_min wall: the wetting (W) reservoir (bottom).
    WReservoir = 2,
    /// Touches the y_max wall: the non-wetting (NW) reservoir (top).
    NwReservoir = 3,
}

/// Which entry-radius formula wall throats use (study `wall_throat`, CLI `--wall-throat`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum WallThroat {
    /// Inscribed circle tangent to the wall line(s) and the sphere(s) (YADE).
    #[default]
    #[value(help = "inscribed circle tangent to wall and spheres (YADE)")]
    Inscribed,
    /// MS-P force balance with straight wall edges.
    #[value(help = "MS-P force balance with straight wall edges")]
    Msp,
}

/// Where the six wall planes are (study `walls = "file-box" | "sphere-bounds"`, CLI `--walls`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum WallPlacement {
    /// At the box of the packing file.
    #[default]
    #[value(help = "at the box of the packing file")]
    FileBox,
    /// At the spheres' bounding box (YADE `boundaryUseMaxMin`).
    #[value(help = "at the spheres' bounding box (YADE boundaryUseMaxMin)")]
    SphereBounds,
}

/// Network build options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetworkOptions {
    pub wall_throat: WallThroat,
    pub walls: WallPlacement,
    /// Surface tension γ (N/m) for p_e = γ / r_e (default 0.0728, YADE `surfaceTension`).
    pub gamma: f64,
    /// MS-P root finder (default Brent; `YadeBisection` for bit-parity with YADE).
    pub msp_solver: MspSolver,
}

impl Default for NetworkOptions {
    fn default() -> Self {
        Self {
            wall_throat: WallThroat::default(),
            walls: WallPlacement::default(),
            gamma: 0.0728,
            msp_solver: MspSolver::default(),
        }
    }
}

/// Marker for "no throat" in [`PoreNetwork::pore_throats`] (a hull facet).
pub const NO_THROAT: u32 = u32::MAX;

/// The pore network in struct-of-arrays form. Pore p and throat t index the vectors.
#[derive(Debug, Clone, Default)]
pub struct PoreNetwork {
    /// Wall planes actually used: min/max along x, y, z.
    pub bbox: crate::packing::Aabb,
    /// Number of spheres (vertices 6.. of the triangulation).
    pub n_spheres: usize,
    // --- per pore ---
    /// Vertex ids (0–5 walls, 6+k sphere k).
    pub pore_vertices: Vec<[u32; 4]>,
    /// Total tetrahedron (or prism/box) volume.
    pub pore_total_volume: Vec<f64>,
    /// Void volume = total − solid sectors.
    pub pore_volume: Vec<f64>,
    /// Power centre (weighted circumcentre), on the wall planes for wall cells.
    pub pore_center: Vec<[f64; 3]>,
    /// Barycentre of the real (sphere) vertices.
    pub pore_barycenter: Vec<[f64; 3]>,
    /// Bit k set when wall k is a vertex.
    pub pore_walls: Vec<u8>,
    pub pore_class: Vec<PoreClass>,
    /// Throats of the pore, facet i opposite vertex i (`u32::MAX` on the hull).
    pub pore_throats: Vec<[u32; 4]>,
    // --- per throat ---
    pub throat_pores: Vec<[u32; 2]>,
    pub throat_vertices: Vec<[u32; 3]>,
    pub throat_area: Vec<f64>,
    pub throat_void_area: Vec<f64>,
    /// Sphere cross-section (sector) area per vertex (0 for walls).
    pub throat_sector_area: Vec<[f64; 3]>,
    /// Solid contour length per vertex.
    pub throat_solid_length: Vec<[f64; 3]>,
    /// MS-P (or inscribed) entry radius r_e (m).
    pub throat_entry_radius: Vec<f64>,
    /// Entry capillary pressure p_e = γ / r_e (Pa) (thesis eq. 3.4); +∞ when r_e = 0.
    pub throat_entry_pressure: Vec<f64>,
    /// Inscribed-circle radius (the MS-P upper bound r_max; appendix).
    pub throat_inscribed_radius: Vec<f64>,
    /// Bit k set when wall k is a vertex of the throat.
    pub throat_walls: Vec<u8>,
    // --- per sphere pair (triangulation edge), CSR ---
    /// Edge e joins vertices `edge_vertices[e]` (ids as above, smaller first), walls included.
    pub edge_vertices: Vec<[u32; 2]>,
    /// Pores around edge e: `edge_pores[edge_pore_offsets[e]..edge_pore_offsets[e + 1]]`.
    pub edge_pore_offsets: Vec<u32>,
    pub edge_pores: Vec<u32>,
    /// Surface tension used for the entry pressures.
    pub gamma: f64,
    /// Number-mean sphere diameter D̄ (for p̄ = p·D̄/γ, thesis eq. 4.1).
    pub d_mean: f64,
}

impl PoreNetwork {
    pub fn n_pores(&self) -> usize {
        self.pore_vertices.len()
    }
    pub fn n_throats(&self) -> usize {
        self.throat_pores.len()
    }
    pub fn n_edges(&self) -> usize {
        self.edge_vertices.len()
    }
    /// Pores incident to edge e (sphere pair).
    pub fn edge_pores(&self, e: usize) -> &[u32] {
        &self.edge_pores[self.edge_pore_offsets[e] as usize..self.edge_pore_offsets[e + 1] as usize]
    }
    /// Σ pore void volume.
    pub fn void_volume(&self) -> f64 {
        self.pore_volume.iter().sum()
    }
    /// Σ pore total volume (= box volume when the decomposition tiles the box).
    pub fn total_volume(&self) -> f64 {
        self.pore_total_volume.iter().sum()
    }
}
