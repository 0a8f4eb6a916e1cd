//! Fluid forces on the grains and walls (thesis §3.3, eqs. 3.11–3.19) in linear form: the force
//! on body v is F_v = Σ_c p_c·u(c, v) over the pores c incident to v (YADE
//! `unitForceVectors`, yade-2pfv.md §6), with u split into a pressure part u^c (eq. 3.12) and
//! an interfacial part u^t (eqs. 3.16–3.18).
//!
//! For pore c and each of its throats (facet j opposite vertex j, unit normal n pointing into
//! c, area a, fluid area A_f, per facet vertex y the sector σ_y and solid contour length ℓ_y):
//! * **pressure on the sectors** (eq. 3.12, projected on the planar sectors as §3.3.1 says):
//!   u^c(c, y) −= σ_y·n for every sphere y of the facet — by the divergence theorem over the
//!   wedge of sphere y inside c (∮ n dS = 0), the pressure on the wetted cap equals minus the
//!   pressure on its planar faces;
//! * **wall footprint**: if vertex j is wall w, u^c(c, w) −= |a·n_a(w)|·n_w (n_w inward): p_c
//!   on the projection of the facet onto the wall, which tiles the wall;
//! * **fluid area shared by contour lengths** (eqs. 3.16–3.18): u^t(c, y) −= A_f·n·ℓ_y/Σℓ for
//!   every facet vertex y (walls take their share through their ℓ). Summed over the two pores
//!   of a throat this is −(p_c − p_nb)·A_f·n·ℓ_y/Σℓ, eq. 3.17–3.18 with p^n − p^w the jump
//!   across a W/NW facet, zero inside one phase; so F^t* is the interfacial term.
//!
//! Inside one phase everything cancels facet by facet (the two sides have opposite n and the
//! same a, A_f, σ, ℓ); at a W/NW facet the net force is (p_n − p_w)·(A_f + Σσ) toward the W
//! side, = (p_n − p_w)·a with the default fluid area ("the meniscus pulls the grains toward the
//! water"). There is no torque: every term acts at the sphere centre.
//!
//! # Differences from YADE 2023.02a (`computeFacetPoreForcesWithCache`, `fluidForce`)
//! * **Orientation**: by the exact orientation of the cell ([`crate::network::orient`]), not
//!   by power centres: YADE's rule can flip a facet of an obtuse or sliver cell whose power
//!   centre lies outside it (research note §7.8). On the N1000 fixture no facet is flipped:
//!   every cell's u equals YADE's (tests/forces.rs).
//! * **Fluid area**: default [`FluidArea::Network`] = a − Σσ (the network's void area), so that
//!   a W/NW facet transmits exactly (p_n − p_w)·a and every pore's vectors close
//!   (Σ_v u(c, v) = 0). [`FluidArea::Yade`] uses YADE's |a − Σσ + S0|: the overlap correction
//!   S0 (the segment of a sphere crossing the opposite edge) enters the fluid area while the
//!   sector term still counts it as solid, so a facet with S0 > 0 transmits Δp·(a + S0) and its
//!   two pores do not close (±S0·n). This — not an orientation flip — is the non-closure of the
//!   fixture cells 3968/2416 (facet {884, 448, 969}, S0 = 1.585e-9 m²) and 3087/1226: our Yade
//!   mode reproduces it, the Network mode has closure 0.
//! * YADE leaves A_f = 0 when the two power centres coincide; we do not.
//! * Wall facets use the plane-limit geometry of `network` (YADE's huge wall spheres):
//!   footprints tile each wall exactly; wall-cell quantities differ from YADE by ~1e-4.
//! * A facet of zero area (collinear centres) has no normal and contributes nothing (YADE: NaN).
//! * The 2016 first-call doubling and the never-invalidated cache are not reproduced: the
//!   vectors are a pure function of (packing, network).

use super::ForceError;
use crate::geometry::WALLS;
use crate::network::orient::{inward, throat_normals};
use crate::network::walls::Walls;
use crate::network::FACET_VERTICES;
use crate::network::{PoreNetwork, NO_THROAT};
use rayon::prelude::*;

type V3 = [f64; 3];

/// Which fluid area A_f the interfacial term uses (module docs; CLI `--fluid-area`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum FluidArea {
    /// a − Σσ: the network's `throat_void_area`; a W/NW facet transmits Δp·a exactly.
    #[default]
    Network,
    /// YADE's |a − Σσ + S0| (`facetFluidSurfacesRatio`·a).
    Yade,
}

/// How a wall takes its share of a facet's interfacial force (issue 25, Deliver 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum WallForces {
    /// YADE's `computeFacetPoreForcesWithCache`: a wall vertex of a facet takes its contour
    /// share ℓ_w/Σℓ of the interfacial force along the facet normal, so a lateral wall of a
    /// facet at the top NW boundary takes a vertical force (≈ 2–3 % of s·A on 1000–4000
    /// spheres, issue 25) that never reaches the grains.
    #[default]
    Yade,
    /// A flat frictionless wall takes normal forces only: the wall keeps the normal part of its
    /// share and the tangential part goes to the facet's spheres in proportion to their
    /// contour lengths (to them equally where those are 0), so each facet still transmits
    /// the same total force (Σ_v u(c, v) unchanged).
    Normal,
}

/// Options of [`ForceVectors::new`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct ForceOptions {
    pub fluid_area: FluidArea,
    pub wall_forces: WallForces,
}

/// The cached linear map pressures → forces: u^c and u^t per (pore, local vertex), and the
/// incidence lists per body (vertex id: 0–5 walls, 6 + k sphere k).
#[derive(Debug, Clone)]
pub struct ForceVectors {
    /// Pressure part (eq. 3.12 sectors, wall footprints), N/Pa.
    pub uc: Vec<[V3; 4]>,
    /// Interfacial part (eqs. 3.16–3.18), N/Pa.
    pub ut: Vec<[V3; 4]>,
    /// Incidences of body v: `inc[inc_offsets[v]..inc_offsets[v + 1]]`, entries 4·pore + local
    /// index, in ascending order.
    pub inc_offsets: Vec<u32>,
    pub inc: Vec<u32>,
    /// The pores' vertex ids (a copy of `pore_vertices`).
    pub vertices: Vec<[u32; 4]>,
}

/// Forces per body (vertex id order: walls 0–5, then the spheres), N.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyForces {
    /// F^c: pressure on the wetted surfaces (eq. 3.12); the whole force of a wall.
    pub pressure: Vec<V3>,
    /// F^t*: the interfacial term (eqs. 3.16–3.18).
    pub interfacial: Vec<V3>,
}

impl BodyForces {
    /// Total force F = F^c + F^t* on body v (eq. 3.19).
    #[inline]
    pub fn total(&self, v: usize) -> V3 {
        let (a, b) = (self.pressure[v], self.interfacial[v]);
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }
    pub fn n_bodies(&self) -> usize {
        self.pressure.len()
    }
}

#[inline]
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Gives the force `handed` to the sphere vertices of a facet (local indices `locs`, vertex ids
/// `tv`, contour lengths `l`) in proportion to their contour lengths, equally where those are
/// all 0 ([`WallForces::Normal`]).
fn hand_to_spheres(ut: &mut [V3; 4], locs: &[usize; 3], tv: &[u32; 3], l: &[f64; 3], handed: V3) {
    let spheres = (0..3).filter(|&k| tv[k] >= WALLS);
    let lsum: f64 = spheres.clone().map(|k| l[k]).sum();
    let count = spheres.clone().count();
    for k in spheres {
        let w = if lsum > 0.0 {
            l[k] / lsum
        } else {
            1.0 / count as f64
        };
        axpy(&mut ut[locs[k]], w, handed);
    }
}

#[inline]
fn axpy(acc: &mut V3, s: f64, x: V3) {
    acc[0] += s * x[0];
    acc[1] += s * x[1];
    acc[2] += s * x[2];
}

impl ForceVectors {
    /// The force vectors of `network` built from the packing spheres `centers`, `radii`.
    pub fn new(
        network: &PoreNetwork,
        centers: &[[f64; 3]],
        radii: &[f64],
        opts: ForceOptions,
    ) -> Result<Self, ForceError> {
        let n = network.n_pores();
        let nt = network.n_throats();
        if centers.len() != network.n_spheres || radii.len() != network.n_spheres {
            return Err(ForceError::Spheres {
                centers: centers.len(),
                radii: radii.len(),
                network: network.n_spheres,
            });
        }
        for (name, len) in [
            ("pore_throats", network.pore_throats.len()),
            ("pore_walls", network.pore_walls.len()),
        ] {
            if len != n {
                return Err(ForceError::Column {
                    name,
                    len,
                    expected: n,
                });
            }
        }
        for (name, len) in [
            ("throat_vertices", network.throat_vertices.len()),
            ("throat_area", network.throat_area.len()),
            ("throat_void_area", network.throat_void_area.len()),
            ("throat_sector_area", network.throat_sector_area.len()),
            ("throat_solid_length", network.throat_solid_length.len()),
        ] {
            if len != nt {
                return Err(ForceError::Column {
                    name,
                    len,
                    expected: nt,
                });
            }
        }
        let nv = network.n_spheres + WALLS as usize;
        if let Some(v) = network
            .pore_vertices
            .iter()
            .flatten()
            .find(|&&v| v as usize >= nv)
        {
            return Err(ForceError::Invalid(format!("vertex id {v} out of range")));
        }
        let tn = throat_normals(network, centers, radii);
        let mut uc = vec![[[0.0; 3]; 4]; n];
        let mut ut = vec![[[0.0; 3]; 4]; n];
        uc.par_iter_mut()
            .zip(ut.par_iter_mut())
            .enumerate()
            .for_each(|(c, (uc, ut))| {
                let cell = network.pore_vertices[c];
                for (j, &t) in network.pore_throats[c].iter().enumerate() {
                    if t == NO_THROAT {
                        continue;
                    }
                    let t = t as usize;
                    let side = if network.throat_pores[t][0] as usize == c {
                        1.0
                    } else {
                        -1.0
                    };
                    let n0 = tn.normal[t];
                    let nrm = [side * n0[0], side * n0[1], side * n0[2]];
                    // wall footprint: p on the projection of facet j onto wall j
                    if cell[j] < WALLS {
                        let w = cell[j] as usize;
                        let foot = (network.throat_area[t] * nrm[Walls::axis(w)]).abs();
                        axpy(&mut uc[j], -foot, inward(w));
                    }
                    let af = match opts.fluid_area {
                        FluidArea::Network => network.throat_void_area[t],
                        FluidArea::Yade => tn.yade_fluid_area[t],
                    };
                    let l = network.throat_solid_length[t];
                    let lsum = l[0] + l[1] + l[2];
                    let sig = network.throat_sector_area[t];
                    let tv = network.throat_vertices[t];
                    // the tangential parts the walls hand to the spheres (WallForces::Normal)
                    let mut handed = [0.0; 3];
                    let mut locs = [0usize; 3];
                    for k in 0..3 {
                        // local index of the facet vertex in c (facet j's vertices)
                        let loc = FACET_VERTICES[j]
                            .into_iter()
                            .find(|&i| cell[i] == tv[k])
                            .unwrap_or(j);
                        locs[k] = loc;
                        if lsum > 0.0 {
                            let share = -(af * (l[k] / lsum));
                            if tv[k] < WALLS && opts.wall_forces == WallForces::Normal {
                                let n_w = inward(tv[k] as usize);
                                let normal = share * dot(nrm, n_w);
                                axpy(&mut ut[loc], normal, n_w);
                                axpy(&mut handed, share, nrm);
                                axpy(&mut handed, -normal, n_w);
                            } else {
                                axpy(&mut ut[loc], share, nrm);
                            }
                        }
                        if tv[k] >= WALLS {
                            axpy(&mut uc[loc], -sig[k], nrm);
                        }
                    }
                    if handed != [0.0; 3] {
                        hand_to_spheres(ut, &locs, &tv, &l, handed);
                    }
                }
            });
        // incidence lists (counting sort by vertex, pores ascending)
        let mut inc_offsets = vec![0u32; nv + 1];
        for cell in &network.pore_vertices {
            for &v in cell {
                inc_offsets[v as usize + 1] += 1;
            }
        }
        for v in 0..nv {
            inc_offsets[v + 1] += inc_offsets[v];
        }
        let mut fill = inc_offsets.clone();
        let mut inc = vec![0u32; 4 * n];
        for (c, cell) in network.pore_vertices.iter().enumerate() {
            for (i, &v) in cell.iter().enumerate() {
                let f = &mut fill[v as usize];
                inc[*f as usize] = (4 * c + i) as u32;
                *f += 1;
            }
        }
        Ok(Self {
            uc,
            ut,
            inc_offsets,
            inc,
            vertices: network.pore_vertices.clone(),
        })
    }

    pub fn n_pores(&self) -> usize {
        self.uc.len()
    }
    pub fn n_bodies(&self) -> usize {
        self.inc_offsets.len() - 1
    }
    /// Entries 4·pore + local index of body v.
    #[inline]
    pub fn incidences(&self, v: usize) -> &[u32] {
        &self.inc[self.inc_offsets[v] as usize..self.inc_offsets[v + 1] as usize]
    }
    /// u(c, v) = u^c + u^t of pore c on its local vertex i.
    #[inline]
    pub fn u(&self, c: usize, i: usize) -> V3 {
        let (a, b) = (self.uc[c][i], self.ut[c][i]);
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }

    /// Full evaluation F_v = Σ_c p_c·u(c, v) for every body (eq. 3.19): one pass over the
    /// pores in ascending order scattering into their four bodies, so every body sums its
    /// terms in ascending pore order (the same order as a gather over [`Self::incidences`])
    /// and the result does not depend on the thread count. Serial: the u columns are read
    /// sequentially and the force columns stay in cache, which beats a parallel gather whose
    /// per-body incidences jump through the pore columns (benches/forces.rs).
    pub fn evaluate(&self, pressures: &[f64]) -> Result<BodyForces, ForceError> {
        if pressures.len() != self.n_pores() {
            return Err(ForceError::Column {
                name: "pressures",
                len: pressures.len(),
                expected: self.n_pores(),
            });
        }
        let nb = self.n_bodies();
        let mut pressure = vec![[0.0; 3]; nb];
        let mut interfacial = vec![[0.0; 3]; nb];
        for (c, &p) in pressures.iter().enumerate() {
            for (i, &v) in self.vertices[c].iter().enumerate() {
                axpy(&mut pressure[v as usize], p, self.uc[c][i]);
                axpy(&mut interfacial[v as usize], p, self.ut[c][i]);
            }
        }
        Ok(BodyForces {
            pressure,
            interfacial,
        })
    }
}
