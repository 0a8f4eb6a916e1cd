//! The pore network of the 2PFV model: pores = finite tetrahedra of the regular triangulation of
//! spheres + walls, throats = their shared facets (ARCHITECTURE.md §4).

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

/// Which entry-radius formula wall throats use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WallThroat {
    /// Inscribed circle tangent to the wall line(s) and the sphere(s) (YADE).
    #[default]
    Inscribed,
    /// MS-P force balance with straight wall edges.
    Msp,
}

/// Where the six wall planes are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WallPlacement {
    /// At the box of the packing file.
    #[default]
    FileBox,
    /// At the spheres' bounding box (YADE `boundaryUseMaxMin`).
    SphereBounds,
}

/// Network build options.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NetworkOptions {
    pub wall_throat: WallThroat,
    pub walls: WallPlacement,
    /// Surface tension γ (N/m) for p_e = γ / r_e.
    pub gamma: f64,
}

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
    /// Entry capillary pressure p_e = γ / r_e (Pa) (thesis eq. 3.10).
    pub throat_entry_pressure: Vec<f64>,
}

impl PoreNetwork {
    pub fn n_pores(&self) -> usize {
        self.pore_vertices.len()
    }
    pub fn n_throats(&self) -> usize {
        self.throat_pores.len()
    }
}
