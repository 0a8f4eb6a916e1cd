//! Adjacency (CSR) of the two graphs drainage walks: the invasion graph (throats open to NW,
//! with their entry pressures) and the W-connectivity graph (throats that carry W connectivity
//! to the W reservoir), both as the side mode defines them ([`Side`]).

use super::{DrainageError, Side};
use crate::network::{PoreClass, PoreNetwork};

/// Compressed adjacency: neighbours of pore p are `nbr[start[p]..start[p+1]]`, each with the
/// key of entering the neighbour through that throat.
#[derive(Debug, Clone, Default)]
pub struct Csr<T> {
    pub start: Vec<u32>,
    pub nbr: Vec<(u32, T)>,
}

impl<T: Copy> Csr<T> {
    #[inline]
    pub fn of(&self, p: usize) -> &[(u32, T)] {
        &self.nbr[self.start[p] as usize..self.start[p + 1] as usize]
    }
}

/// The throat graph (every throat, both directions) plus pore roles.
#[derive(Debug, Clone)]
pub struct Graphs<T> {
    /// Neighbour and invasion key into the neighbour (`closed` when the throat is closed to the
    /// NW phase in that direction or the neighbour cannot be invaded). W connectivity uses every
    /// entry whose two pores are W members.
    pub adj: Csr<T>,
    /// Pore takes part in the W phase (Interior, WReservoir, Side unless closed-inert).
    pub w_member: Vec<bool>,
    /// Pore is a W-reservoir pore.
    pub w_reservoir: Vec<bool>,
}

/// Check the columns drainage reads.
pub fn validate(network: &PoreNetwork) -> Result<(), DrainageError> {
    let n = network.n_pores();
    let nt = network.n_throats();
    let check = |column: &'static str, len: usize, expected: usize| {
        if len == expected {
            Ok(())
        } else {
            Err(DrainageError::ColumnLength {
                column,
                len,
                expected,
            })
        }
    };
    check("pore_class", network.pore_class.len(), n)?;
    check("pore_walls", network.pore_walls.len(), n)?;
    check("pore_volume", network.pore_volume.len(), n)?;
    check("pore_center", network.pore_center.len(), n)?;
    check(
        "throat_entry_pressure",
        network.throat_entry_pressure.len(),
        nt,
    )?;
    for (t, tp) in network.throat_pores.iter().enumerate() {
        for &p in tp {
            if p as usize >= n {
                return Err(DrainageError::ThroatPore {
                    throat: t,
                    pore: p,
                    n_pores: n,
                });
            }
        }
    }
    Ok(())
}

/// Pore roles in a side mode.
pub struct Roles {
    /// Can be invaded (Interior or Side, not inert).
    pub invadable: Vec<bool>,
    /// Takes part in the W phase (not NW reservoir, not inert).
    pub w_member: Vec<bool>,
    pub w_reservoir: Vec<bool>,
}

impl Roles {
    pub fn new(network: &PoreNetwork, side: Side) -> Self {
        let class = &network.pore_class;
        let inert = |c: PoreClass| side == Side::Closed && c == PoreClass::Side;
        Self {
            invadable: class
                .iter()
                .map(|&c| matches!(c, PoreClass::Interior | PoreClass::Side) && !inert(c))
                .collect(),
            w_member: class
                .iter()
                .map(|&c| c != PoreClass::NwReservoir && !inert(c))
                .collect(),
            w_reservoir: class.iter().map(|&c| c == PoreClass::WReservoir).collect(),
        }
    }
}

/// Whether throat `t` (between distinct pores `a`, `b`) is open to the NW phase in the side
/// mode: NaN or +∞ entry pressures never are (YADE: NaN radii are impermeable, yade-2pfv.md
/// §7.9).
#[inline]
fn passable(network: &PoreNetwork, side: Side, t: usize, a: usize, b: usize) -> bool {
    let pe = network.throat_entry_pressure[t];
    let inert = |p: usize| side == Side::Closed && network.pore_class[p] == PoreClass::Side;
    !(pe.is_nan() || pe == f64::INFINITY)
        && match side {
            Side::Open => true,
            Side::Closed => !inert(a) && !inert(b),
            // Closed when both pores have a wall vertex (yade-2pfv.md §3).
            Side::ClosedThroats => network.pore_walls[a] == 0 || network.pore_walls[b] == 0,
        }
}

/// Invasion edges for the per-step cascade without pore-body criterion, where the key of a
/// throat is the same in both directions: the throats between two pores that are each
/// invadable or NW reservoir (at least one invadable), open in the side mode, whose step
/// `key(p_e)` is below `k_max`; returned grouped by step (list k, throat order inside a
/// step). Entering a non-invadable pore is never possible, and a throat leaving
/// one is only usable from the NW reservoir, so these are exactly the usable throats of the
/// directed graph of [`Graphs::build`].
pub fn step_edges(
    network: &PoreNetwork,
    side: Side,
    roles: &Roles,
    k_max: u32,
    key: impl Fn(f64) -> u32,
) -> Vec<Vec<[u32; 2]>> {
    let class = &network.pore_class;
    let reach = |p: usize| roles.invadable[p] || class[p] == PoreClass::NwReservoir;
    // One pass, one growing list per step (K is small; no per-throat key column).
    let mut by_step: Vec<Vec<[u32; 2]>> = vec![Vec::new(); k_max as usize];
    for (t, &[a, b]) in network.throat_pores.iter().enumerate() {
        let (ai, bi) = (a as usize, b as usize);
        if ai == bi
            || !(roles.invadable[ai] || roles.invadable[bi])
            || !(reach(ai) && reach(bi))
            || !passable(network, side, t, ai, bi)
        {
            continue;
        }
        if let Some(list) = by_step.get_mut(key(network.throat_entry_pressure[t]) as usize) {
            list.push([a, b]);
        }
    }
    by_step
}

impl<T: Copy + Default> Graphs<T> {
    /// Build with `key(threshold)` mapping an entry threshold (Pa) to the key type and `closed`
    /// marking impassable directions.
    pub fn build(
        network: &PoreNetwork,
        side: Side,
        body: Option<&[f64]>,
        closed: T,
        key: impl Fn(f64) -> T,
    ) -> Result<Self, DrainageError> {
        validate(network)?;
        let n = network.n_pores();
        if let Some(b) = body {
            if b.len() != n {
                return Err(DrainageError::ColumnLength {
                    column: "pore_body_pressure",
                    len: b.len(),
                    expected: n,
                });
            }
        }
        let class = &network.pore_class;
        let inert = |p: usize| side == Side::Closed && class[p] == PoreClass::Side;
        let invadable =
            |p: usize| matches!(class[p], PoreClass::Interior | PoreClass::Side) && !inert(p);
        let w_member: Vec<bool> = (0..n)
            .map(|p| class[p] != PoreClass::NwReservoir && !inert(p))
            .collect();
        let w_reservoir: Vec<bool> = class.iter().map(|c| *c == PoreClass::WReservoir).collect();
        // Entry threshold into pore q: max(p_e, γ/R_body(q)) (YADE's two strict criteria,
        // yade-2pfv.md §4); NaN body values are ignored.
        let into = |q: usize, pe: f64| match body {
            Some(b) if b[q] > pe => b[q],
            _ => pe,
        };
        let mut start = vec![0u32; n + 1];
        for &[a, b] in &network.throat_pores {
            if a != b {
                start[a as usize + 1] += 1;
                start[b as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill: Vec<u32> = start[..n].to_vec();
        let mut nbr = vec![(0u32, T::default()); start[n] as usize];
        for (t, &[a, b]) in network.throat_pores.iter().enumerate() {
            let (ai, bi) = (a as usize, b as usize);
            if ai == bi {
                continue;
            }
            let pe = network.throat_entry_pressure[t];
            let passable = passable(network, side, t, ai, bi);
            let (inv_a, inv_b) = (passable && invadable(ai), passable && invadable(bi));
            let (k_ab, k_ba) = match (body, inv_a, inv_b) {
                (_, false, false) => (closed, closed),
                // Same threshold both ways: one key evaluation.
                (None, true, true) => {
                    let k = key(pe);
                    (k, k)
                }
                _ => (
                    if inv_b { key(into(bi, pe)) } else { closed },
                    if inv_a { key(into(ai, pe)) } else { closed },
                ),
            };
            nbr[fill[ai] as usize] = (b, k_ab);
            fill[ai] += 1;
            nbr[fill[bi] as usize] = (a, k_ba);
            fill[bi] += 1;
        }
        Ok(Self {
            adj: Csr { start, nbr },
            w_member,
            w_reservoir,
        })
    }
}
