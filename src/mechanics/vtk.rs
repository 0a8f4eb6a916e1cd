//! Legacy-VTK (ASCII) export of one drainage step for ParaView: the pores as the tetrahedra
//! they are (as YADE's `savePhaseVtk`), with the spheres alongside and, optionally, the fluid
//! force on every sphere as point vectors (glyphs, as thesis fig. 4.7; slices as figs. 4.4–4.6).
//!
//! One unstructured grid:
//! * points 0..n: the sphere centres (sphere k is point k); then, per wall vertex of a pore, an
//!   extra point: the barycentre of the pore's real vertices projected onto that wall (the
//!   pore's footprint there — a wall has no position of its own);
//! * cells 0..n_pores: `VTK_TETRA` (10), pore p is cell p; then one `VTK_VERTEX` (1) per sphere;
//! * cell data: `kind` (0 pore, 1 sphere), `state` (0 W, 1 NW, 2 trapped W; −1 for spheres),
//!   `class` (pore class as u8; −1 for spheres), `pressure` (Pa; 0 for spheres);
//! * point data: `radius` (0 on extra points) and, with forces, vectors `F`, `F_c`, `F_t` (N; 0
//!   on extra points).
//!
//! Numbers are written with `{:e}` (shortest round-trip), so a reader gets the exact doubles.
//!
//! Checked with an independent reader (meshio 5.3.5, one-off, 2026-12-16): the N1000 file of
//! `porestudy forces --pc-norm 10 --vtk` reads as 5484 `tetra` + 1000 `vertex` cells, 2248
//! points, cell data kind/state/class/pressure and point data radius/F/F_c/F_t; the sphere
//! points and `F` equal the CSV's centres and forces exactly. tests/forces.rs parses the
//! structure itself.

use super::{pore_pressures, BodyForces, ForceError};
use crate::drainage::{Events, PoreState};
use crate::geometry::WALLS;
use crate::network::PoreNetwork;
use std::io::Write;

/// Errors of [`write_phase_vtk`].
#[derive(Debug, thiserror::Error)]
pub enum VtkError {
    #[error(transparent)]
    Force(#[from] ForceError),
    #[error("writing VTK: {0}")]
    Io(#[from] std::io::Error),
}

/// Write the pores (tetrahedra), spheres and optional sphere forces at schedule step `step`.
#[allow(clippy::too_many_arguments)]
pub fn write_phase_vtk<W: Write>(
    w: &mut W,
    network: &PoreNetwork,
    centers: &[[f64; 3]],
    radii: &[f64],
    events: &Events,
    step: usize,
    p_n: f64,
    forces: Option<&BodyForces>,
) -> Result<(), VtkError> {
    let ns = network.n_spheres;
    if centers.len() != ns || radii.len() != ns {
        return Err(ForceError::Spheres {
            centers: centers.len(),
            radii: radii.len(),
            network: ns,
        }
        .into());
    }
    if let Some(f) = forces {
        if f.n_bodies() != ns + WALLS as usize || f.interfacial.len() != f.n_bodies() {
            return Err(ForceError::Column {
                name: "forces",
                len: f.n_bodies(),
                expected: ns + WALLS as usize,
            }
            .into());
        }
    }
    let pressures = pore_pressures(network, events, step, p_n)?;
    let pc = events.schedule.pc[step];
    let np = network.n_pores();
    // extra points for wall vertices
    let mut extra: Vec<[f64; 3]> = Vec::new();
    let mut conn: Vec<[usize; 4]> = Vec::with_capacity(np);
    let coord = [
        network.bbox.min[0],
        network.bbox.max[0],
        network.bbox.min[1],
        network.bbox.max[1],
        network.bbox.min[2],
        network.bbox.max[2],
    ];
    for (p, cell) in network.pore_vertices.iter().enumerate() {
        conn.push(cell.map(|v| {
            if v < WALLS {
                let mut q = network.pore_barycenter[p];
                q[v as usize / 2] = coord[v as usize];
                extra.push(q);
                ns + extra.len() - 1
            } else {
                (v - WALLS) as usize
            }
        }));
    }
    let npts = ns + extra.len();
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(
        w,
        "porestudy pores and spheres at step {step}, pc = {pc:e} Pa, p_n = {p_n:e} Pa"
    )?;
    writeln!(w, "ASCII\nDATASET UNSTRUCTURED_GRID")?;
    writeln!(w, "POINTS {npts} double")?;
    for c in centers.iter().chain(&extra) {
        writeln!(w, "{:e} {:e} {:e}", c[0], c[1], c[2])?;
    }
    let ncells = np + ns;
    writeln!(w, "CELLS {ncells} {}", 5 * np + 2 * ns)?;
    for c in &conn {
        writeln!(w, "4 {} {} {} {}", c[0], c[1], c[2], c[3])?;
    }
    for k in 0..ns {
        writeln!(w, "1 {k}")?;
    }
    writeln!(w, "CELL_TYPES {ncells}")?;
    for _ in 0..np {
        writeln!(w, "10")?;
    }
    for _ in 0..ns {
        writeln!(w, "1")?;
    }
    writeln!(w, "CELL_DATA {ncells}")?;
    writeln!(w, "SCALARS kind int 1\nLOOKUP_TABLE default")?;
    for i in 0..ncells {
        writeln!(w, "{}", u8::from(i >= np))?;
    }
    writeln!(w, "SCALARS state int 1\nLOOKUP_TABLE default")?;
    for p in 0..np {
        let s: PoreState = events.state(p, pc);
        writeln!(w, "{}", s as u8)?;
    }
    for _ in 0..ns {
        writeln!(w, "-1")?;
    }
    writeln!(w, "SCALARS class int 1\nLOOKUP_TABLE default")?;
    for c in &network.pore_class {
        writeln!(w, "{}", *c as u8)?;
    }
    for _ in 0..ns {
        writeln!(w, "-1")?;
    }
    writeln!(w, "SCALARS pressure double 1\nLOOKUP_TABLE default")?;
    for x in &pressures {
        writeln!(w, "{x:e}")?;
    }
    for _ in 0..ns {
        writeln!(w, "0")?;
    }
    writeln!(w, "POINT_DATA {npts}")?;
    writeln!(w, "SCALARS radius double 1\nLOOKUP_TABLE default")?;
    for r in radii {
        writeln!(w, "{r:e}")?;
    }
    for _ in 0..extra.len() {
        writeln!(w, "0")?;
    }
    if let Some(f) = forces {
        type Pick = fn(&BodyForces, usize) -> [f64; 3];
        let parts: [(&str, Pick); 3] = [
            ("F", |f, v| f.total(v)),
            ("F_c", |f, v| f.pressure[v]),
            ("F_t", |f, v| f.interfacial[v]),
        ];
        for (name, pick) in parts {
            writeln!(w, "VECTORS {name} double")?;
            for k in 0..ns {
                let x = pick(f, k + WALLS as usize);
                writeln!(w, "{:e} {:e} {:e}", x[0], x[1], x[2])?;
            }
            for _ in 0..extra.len() {
                writeln!(w, "0 0 0")?;
            }
        }
    }
    Ok(())
}
