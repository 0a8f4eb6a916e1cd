//! Legacy-VTK (ASCII) export of pore states at one imposed pc, for ParaView: an unstructured
//! grid of VTK_VERTEX cells at the pore power centres with point data `state` (0 W, 1 NW,
//! 2 trapped W; [`PoreState`]), `class` ([`crate::network::PoreClass`] as u8), `volume`,
//! `invaded_at` and `trapped_at` (Pa; −1 where the event never happens, since VTK readers do
//! not parse `inf`; NW-reservoir pores have `invaded_at` −1 and `state` 1).

use super::check;
use crate::drainage::{DrainageError, Events, PoreState};
use crate::network::PoreNetwork;
use std::io::Write;

/// Write the pore states at `pc` to `w`.
pub fn write_vtk<W: Write>(
    w: &mut W,
    network: &PoreNetwork,
    events: &Events,
    pc: f64,
) -> Result<(), VtkError> {
    check(network, events)?;
    let n = network.n_pores();
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "porestudy pore states at pc = {pc:e} Pa")?;
    writeln!(w, "ASCII")?;
    writeln!(w, "DATASET UNSTRUCTURED_GRID")?;
    writeln!(w, "POINTS {n} double")?;
    for c in &network.pore_center {
        writeln!(w, "{:e} {:e} {:e}", c[0], c[1], c[2])?;
    }
    writeln!(w, "CELLS {n} {}", 2 * n)?;
    for p in 0..n {
        writeln!(w, "1 {p}")?;
    }
    writeln!(w, "CELL_TYPES {n}")?;
    for _ in 0..n {
        writeln!(w, "1")?;
    }
    writeln!(w, "POINT_DATA {n}")?;
    writeln!(w, "SCALARS state int 1\nLOOKUP_TABLE default")?;
    for p in 0..n {
        let s: PoreState = events.state(p, pc);
        writeln!(w, "{}", s as u8)?;
    }
    writeln!(w, "SCALARS class int 1\nLOOKUP_TABLE default")?;
    for c in &network.pore_class {
        writeln!(w, "{}", *c as u8)?;
    }
    let finite = |x: f64| if x.is_finite() { x } else { -1.0 };
    for (name, col) in [
        ("volume", &network.pore_volume),
        ("invaded_at", &events.invaded_at),
        ("trapped_at", &events.trapped_at),
    ] {
        writeln!(w, "SCALARS {name} double 1\nLOOKUP_TABLE default")?;
        for &x in col.iter() {
            writeln!(w, "{:e}", finite(x))?;
        }
    }
    Ok(())
}

/// Errors of [`write_vtk`].
#[derive(Debug, thiserror::Error)]
pub enum VtkError {
    #[error(transparent)]
    Drainage(#[from] DrainageError),
    #[error("writing VTK: {0}")]
    Io(#[from] std::io::Error),
}
