//! Bridge life cycle during quasi-static drainage on a static packing (thesis §7.3.1, Fig. 7.4;
//! the models of §7.4, research/pendular.md §4): a per-step bridge table from (network,
//! packing, drainage events), and every step's live bridges for the mechanics
//! ([`for_each_step`]; the runner's `bridges` and `capillary_stress` tables).
//!
//! Models ([`Model`]): **Fun** (no bridges; s_w = s_fun), **Fun+Pen** (below) and **Pen**
//! (thesis §7.4.1: bridges on every pair within the detection range from the first step, all
//! water pendular, s_w = s_pen). Pen's pairs are the regular triangulation's sphere–sphere
//! edges (a pair that is not an edge has a third sphere between the two, whose surfaces would
//! cut the bridge; every pair closer than the rupture distance is an edge in practice), all
//! potential from the first step; its bridges follow the reservoir pc with or without trapping
//! (the thesis ran Pen without trapping only; a constant volume fixed at the first, nearly
//! zero pc would be meaningless).
//!
//! - **Potential pairs** (YADE `getPotentialPendularSpheresPair`, research/pendular.md §3.3):
//!   triangulation edges between two spheres whose incident pores are all NW. Drainage is
//!   monotone, so a pair stays potential once it is.
//! - **Formation** (Listing 7.1; D2, D5): at the first step where the pair is potential, at the
//!   reservoir pc of that step, if the spheres touch (D ≤ 0, clamped to contact, D1) or, with
//!   [`Creation::Distant`] (createDistantMeniscii semantics, recommended by the note), if
//!   D < D_rupt(pc).
//! - **With trapping** (thesis §7.2 assumption 1; D3 per-bridge): the volume is fixed at
//!   formation; its pc then follows the geometry (eq. 7.6). The geometry is static here, so the
//!   bridge keeps its state; rupture at D > D_rupt(V) needs the DEM.
//! - **Without trapping** (assumption 2): every bridge follows the reservoir pc (eq. 7.5); it
//!   ruptures when D > D_rupt(pc) and never re-forms (D6); touching pairs keep their bridge at
//!   every pc (D_rupt > 0, thesis §7.4.1: "bridges at contacts are never erased").
//! - **Saturation** (§5.1): s_pen = Σ V_b / V_pores with the same pores as the funicular
//!   s_w (interior + side pores unless side pores are closed); s_w = s_fun + s_pen.
//! - **N̄_m** = 2·N_bridges / N_spheres (§5.2, D8).
//! - Fusion of overlapping menisci: off, as in the thesis (D10).
//! - **σ^pen** (eq. 7.8, research/pendular.md §5.3): (1/V) Σ_b F_b ℓ_b n⊗n over the live
//!   bridges, V the packing's box volume (the sum of the power-cell volumes of eq. 6.5), F_b > 0
//!   attractive, so σ^pen > 0 like pc.

use super::table::{BridgeTables, Miss};
use super::{solve_pc, Pair};
use crate::drainage::{Events, PoreState, Side, Trapping};
use crate::network::{PoreClass, PoreNetwork};
use crate::packing::Packing;
use thiserror::Error;

/// Which potential pairs receive a bridge when they become potential (decision D2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Creation {
    /// Touching pairs only (YADE createDistantMeniscii = false).
    Contact,
    /// Touching pairs and pairs with D < D_rupt(pc) (createDistantMeniscii = true).
    #[default]
    Distant,
}

/// The pendular models of thesis §7.4 (research/pendular.md §4; module docs).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Deserialize, serde::Serialize,
)]
pub enum Model {
    /// Funicular forces only, no bridges (the oedometer runs of ch. 6).
    #[serde(rename = "fun")]
    Fun,
    /// Bridges on every close pair from the first step, no funicular water.
    #[serde(rename = "pen")]
    Pen,
    /// Funicular forces plus bridges on the pairs drained around (Fig. 7.4).
    #[default]
    #[serde(rename = "fun+pen")]
    FunPen,
}

impl Model {
    /// Name as in the study file and the tables.
    pub fn name(self) -> &'static str {
        match self {
            Model::Fun => "fun",
            Model::Pen => "pen",
            Model::FunPen => "fun+pen",
        }
    }
    /// Whether the funicular (2PFV) water and forces take part.
    pub fn funicular(self) -> bool {
        self != Model::Pen
    }
}

/// Options of the pendular extension (default: θ = 0, distant creation, Fun+Pen).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PendularSpec {
    /// Contact angle θ (rad).
    pub theta: f64,
    pub creation: Creation,
    pub model: Model,
}

#[derive(Debug, Error)]
pub enum PendularError {
    #[error("packing has {packing} spheres, network {network}")]
    Mismatch { packing: usize, network: usize },
    #[error("events cover {events} pores, network has {network}")]
    Events { events: usize, network: usize },
    #[error("tables were built for θ = {table} rad, spec asks θ = {spec} rad")]
    Theta { table: f64, spec: f64 },
    #[error("no bridge solution for spheres {i}, {j} at pc = {pc} Pa: {why}")]
    Solve {
        i: usize,
        j: usize,
        pc: f64,
        #[source]
        why: super::BridgeError,
    },
}

/// The per-step bridge table (one row per schedule step).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BridgeSteps {
    pub step: Vec<u32>,
    /// Reservoir pc (Pa).
    pub pc: Vec<f64>,
    /// Live bridges.
    pub n_bridges: Vec<u32>,
    /// Bridges formed at this step.
    pub formed: Vec<u32>,
    /// Bridges ruptured at this step.
    pub ruptured: Vec<u32>,
    /// N̄_m = 2·N_bridges/N_spheres.
    pub menisci_per_particle: Vec<f64>,
    /// Σ V_b (m³).
    pub volume: Vec<f64>,
    /// Funicular W saturation (W and trapped pores).
    pub sw_funicular: Vec<f64>,
    /// s_pen = Σ V_b / V_pores.
    pub sw_pendular: Vec<f64>,
    /// s_w = s_fun + s_pen.
    pub sw_total: Vec<f64>,
    /// Mean bridge force (N); 0 without bridges.
    pub mean_force: Vec<f64>,
    /// σ^pen (eq. 7.8; Pa, > 0 for attraction) in the order xx, yy, zz, xy, xz, yz.
    pub sigma_pen: Vec<[f64; 6]>,
}

/// A live bridge between spheres i < j: its gap (m, reference geometry), volume (m³) and
/// force (N, > 0 attractive along the centre line).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveBridge {
    pub i: usize,
    pub j: usize,
    pub gap: f64,
    pub volume: f64,
    pub force: f64,
}

/// One step as [`for_each_step`] hands it out.
#[derive(Debug)]
pub struct StepView<'a> {
    pub step: usize,
    pub pc: f64,
    /// The live bridges after the step, in a fixed order (formation order).
    pub bridges: &'a [LiveBridge],
}

/// Forces of `bridges` on the spheres (N per sphere, equal and opposite along the centre
/// lines: eq. 7.7's F^pen), accumulated in bridge order (deterministic).
pub fn sphere_forces(packing: &Packing, bridges: &[LiveBridge]) -> Vec<[f64; 3]> {
    let mut f = vec![[0.0; 3]; packing.len()];
    for b in bridges {
        let (ci, cj) = (packing.centers[b.i], packing.centers[b.j]);
        let l = [cj[0] - ci[0], cj[1] - ci[1], cj[2] - ci[2]];
        let len = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        if len > 0.0 {
            for a in 0..3 {
                let fa = b.force * l[a] / len; // attraction: i is pulled toward j
                f[b.i][a] += fa;
                f[b.j][a] -= fa;
            }
        }
    }
    f
}

/// σ^pen = (1/V) Σ_b F_b ℓ_b n⊗n (eq. 7.8; research/pendular.md §5.3) over the box volume V.
pub fn sigma_pen(packing: &Packing, bridges: &[LiveBridge]) -> [f64; 6] {
    let v = packing.bbox.volume();
    let mut s = [0.0; 6];
    for b in bridges {
        let (ci, cj) = (packing.centers[b.i], packing.centers[b.j]);
        let l = [cj[0] - ci[0], cj[1] - ci[1], cj[2] - ci[2]];
        let len = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        if len > 0.0 {
            let k = b.force / len; // F ℓ n_a n_b = F l_a l_b / ℓ
            for (o, (a, c)) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
                .into_iter()
                .enumerate()
            {
                s[o] += k * l[a] * l[c];
            }
        }
    }
    s.map(|x| x / v)
}

type Live = LiveBridge;

/// (volume, force) of an imposed-pressure bridge, or `None` beyond rupture. Tables when given
/// and in range, the direct solver otherwise.
fn bridge_at(
    tables: Option<&BridgeTables>,
    pair: &Pair,
    pc: f64,
) -> Result<Option<(f64, f64)>, super::BridgeError> {
    if let Some(t) = tables {
        match t.pc(pair.r1, pair.r2, pair.gap, pc, pair.gamma) {
            Ok(b) => return Ok(Some((b.volume, b.force))),
            Err(Miss::Ruptured) => return Ok(None),
            Err(Miss::OutOfRange) => {}
        }
    }
    match solve_pc(pair, pc) {
        Ok(b) => Ok(Some((b.volume, b.force))),
        Err(super::BridgeError::BeyondRupture { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}

/// The bridge table at every step of the events' schedule.
pub fn bridge_steps(
    network: &PoreNetwork,
    packing: &Packing,
    events: &Events,
    spec: &PendularSpec,
    tables: Option<&BridgeTables>,
) -> Result<BridgeSteps, PendularError> {
    for_each_step(network, packing, events, spec, tables, |_| {})
}

/// [`bridge_steps`], handing every step's live bridges to `visit` after the step.
pub fn for_each_step(
    network: &PoreNetwork,
    packing: &Packing,
    events: &Events,
    spec: &PendularSpec,
    tables: Option<&BridgeTables>,
    mut visit: impl FnMut(&StepView),
) -> Result<BridgeSteps, PendularError> {
    if packing.len() != network.n_spheres {
        return Err(PendularError::Mismatch {
            packing: packing.len(),
            network: network.n_spheres,
        });
    }
    if events.n_pores() != network.n_pores() {
        return Err(PendularError::Events {
            events: events.n_pores(),
            network: network.n_pores(),
        });
    }
    if let Some(t) = tables {
        if t.spec.theta != spec.theta {
            return Err(PendularError::Theta {
                table: t.spec.theta,
                spec: spec.theta,
            });
        }
    }
    let gamma = events.schedule.gamma;
    let pcs = &events.schedule.pc;
    // Pores counted in the saturation (observe::curve: interior, plus side unless closed).
    let side_counted = events.side != Side::Closed;
    let counted = |p: usize| match network.pore_class[p] {
        PoreClass::Interior => true,
        PoreClass::Side => side_counted,
        _ => false,
    };
    let v_pores: f64 = (0..network.n_pores())
        .filter(|&p| counted(p))
        .map(|p| network.pore_volume[p])
        .sum();

    // Sphere-sphere edges with the pressure from which all their pores are NW (Pen: every
    // edge, potential from the first step; Fun: none).
    let mut candidates: Vec<(f64, usize, usize)> = Vec::new();
    for e in 0..network.n_edges() {
        if spec.model == Model::Fun {
            break;
        }
        let [a, b] = network.edge_vertices[e];
        if a < 6 || b < 6 {
            continue; // bridges to walls are excluded (thesis: ids > 5)
        }
        let at = match spec.model {
            Model::Pen => f64::NEG_INFINITY,
            _ => network
                .edge_pores(e)
                .iter()
                .map(|&p| events.invaded_at[p as usize])
                .fold(f64::NEG_INFINITY, f64::max),
        };
        if at < f64::INFINITY {
            let (i, j) = (a.min(b) as usize - 6, a.max(b) as usize - 6);
            candidates.push((at, i, j));
        }
    }
    // Stable order: by potential pressure, then by edge (already in edge order).
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0));

    let gap = |i: usize, j: usize| {
        let (c, d) = (packing.centers[i], packing.centers[j]);
        let dist = ((c[0] - d[0]).powi(2) + (c[1] - d[1]).powi(2) + (c[2] - d[2]).powi(2)).sqrt();
        dist - packing.radii[i] - packing.radii[j]
    };
    let mut out = BridgeSteps::default();
    let mut live: Vec<Live> = Vec::new();
    let mut next = 0usize;
    for (k, &pc) in pcs.iter().enumerate() {
        let mut ruptured = 0u32;
        // Without trapping (and always in Pen), live bridges follow the reservoir pc (eq. 7.5).
        if events.trapping == Trapping::Without || spec.model == Model::Pen {
            let mut kept = Vec::with_capacity(live.len());
            for b in &live {
                let pair = Pair {
                    r1: packing.radii[b.i],
                    r2: packing.radii[b.j],
                    gap: b.gap,
                    theta: spec.theta,
                    gamma,
                };
                match bridge_at(tables, &pair, pc).map_err(|why| PendularError::Solve {
                    i: b.i,
                    j: b.j,
                    pc,
                    why,
                })? {
                    Some((volume, force)) => kept.push(Live {
                        volume,
                        force,
                        ..*b
                    }),
                    None => ruptured += 1,
                }
            }
            live = kept;
        }
        // New potential pairs form their bridge at this step's pc.
        let mut formed = 0u32;
        while next < candidates.len() && events.happened(candidates[next].0, pc) {
            let (_, i, j) = candidates[next];
            next += 1;
            let g = gap(i, j);
            if spec.creation == Creation::Contact && g > 0.0 {
                continue;
            }
            let pair = Pair {
                r1: packing.radii[i],
                r2: packing.radii[j],
                gap: g,
                theta: spec.theta,
                gamma,
            };
            if let Some((volume, force)) = bridge_at(tables, &pair, pc)
                .map_err(|why| PendularError::Solve { i, j, pc, why })?
            {
                live.push(Live {
                    i,
                    j,
                    gap: g,
                    volume,
                    force,
                });
                formed += 1;
            }
        }
        // Fixed-order sums.
        let vol: f64 = live.iter().map(|b| b.volume).sum();
        let force: f64 = live.iter().map(|b| b.force).sum();
        let w_fun: f64 = if spec.model.funicular() {
            (0..network.n_pores())
                .filter(|&p| counted(p) && events.state(p, pc) != PoreState::NonWet)
                .map(|p| network.pore_volume[p])
                .sum()
        } else {
            0.0
        };
        let (s_fun, s_pen) = (w_fun / v_pores, vol / v_pores);
        out.step.push(k as u32);
        out.pc.push(pc);
        out.n_bridges.push(live.len() as u32);
        out.formed.push(formed);
        out.ruptured.push(ruptured);
        out.menisci_per_particle
            .push(2.0 * live.len() as f64 / packing.len().max(1) as f64);
        out.volume.push(vol);
        out.sw_funicular.push(s_fun);
        out.sw_pendular.push(s_pen);
        out.sw_total.push(s_fun + s_pen);
        out.mean_force.push(if live.is_empty() {
            0.0
        } else {
            force / live.len() as f64
        });
        out.sigma_pen.push(sigma_pen(packing, &live));
        visit(&StepView {
            step: k,
            pc,
            bridges: &live,
        });
    }
    Ok(out)
}
