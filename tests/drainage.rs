//! Drainage events and observables: agreement with independent brute-force references on
//! random networks, conservation and monotonicity properties, and agreement with YADE 2023.02a
//! on YADE's own networks (fixtures/yade/cells_*.csv).

#![allow(clippy::needless_range_loop)] // references index several per-pore columns

use porestudy::drainage::{
    solve, Cascade, DrainageError, DrainageSpec, Events, PoreState, Schedule, Side, Trapping,
};
use porestudy::network::{PoreClass, PoreNetwork};
use porestudy::observe;
use porestudy::packing::Aabb;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

const TRAPS: [Trapping; 2] = [Trapping::With, Trapping::Without];
const SIDES: [Side; 3] = [Side::Open, Side::Closed, Side::ClosedThroats];

// ---------------------------------------------------------------------------------------------
// Synthetic networks
// ---------------------------------------------------------------------------------------------

/// Jittered nx×ny×nz lattice in the unit box (y = drainage axis), each lattice edge kept with
/// probability `keep`, plus a few random diagonals; p_e uniform in [1, 10) (a few repeated
/// values to exercise ties).
fn lattice(nx: usize, ny: usize, nz: usize, keep: f64, seed: u64) -> PoreNetwork {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let id = |i: usize, j: usize, k: usize| (i + nx * (j + ny * k)) as u32;
    let mut net = PoreNetwork {
        bbox: Aabb::new([0.0; 3], [1.0; 3]),
        ..Default::default()
    };
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let mut walls = 0u8;
                if i == 0 {
                    walls |= 1;
                }
                if i + 1 == nx {
                    walls |= 2;
                }
                if j == 0 {
                    walls |= 4;
                }
                if j + 1 == ny {
                    walls |= 8;
                }
                if k == 0 {
                    walls |= 16;
                }
                if k + 1 == nz {
                    walls |= 32;
                }
                push_pore(
                    &mut net,
                    walls,
                    [
                        (i as f64 + 0.5 + 0.3 * (rng.random::<f64>() - 0.5)) / nx as f64,
                        (j as f64 + 0.5 + 0.3 * (rng.random::<f64>() - 0.5)) / ny as f64,
                        (k as f64 + 0.5 + 0.3 * (rng.random::<f64>() - 0.5)) / nz as f64,
                    ],
                    &mut rng,
                );
            }
        }
    }
    let mut edges = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if i + 1 < nx {
                    edges.push((id(i, j, k), id(i + 1, j, k)));
                }
                if j + 1 < ny {
                    edges.push((id(i, j, k), id(i, j + 1, k)));
                }
                if k + 1 < nz {
                    edges.push((id(i, j, k), id(i, j, k + 1)));
                }
                if i + 1 < nx && j + 1 < ny && rng.random::<f64>() < 0.2 {
                    edges.push((id(i, j, k), id(i + 1, j + 1, k)));
                }
            }
        }
    }
    for (a, b) in edges {
        if rng.random::<f64>() < keep {
            push_throat(&mut net, a, b, &mut rng);
        }
    }
    net
}

/// Random geometric-ish graph: n pores at random positions, each joined to ~`deg`/2 random
/// near pores; classes from the position (y < 0.12: W reservoir, y > 0.88: NW reservoir,
/// within 0.1 of a lateral wall: side).
fn random_graph(n: usize, deg: usize, seed: u64) -> PoreNetwork {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut net = PoreNetwork {
        bbox: Aabb::new([0.0; 3], [1.0; 3]),
        ..Default::default()
    };
    for _ in 0..n {
        let c = [
            rng.random::<f64>(),
            rng.random::<f64>(),
            rng.random::<f64>(),
        ];
        let mut walls = 0u8;
        for (d, bits) in [(0usize, (1u8, 2u8)), (2, (16, 32))] {
            if c[d] < 0.1 {
                walls |= bits.0;
            }
            if c[d] > 0.9 {
                walls |= bits.1;
            }
        }
        if c[1] < 0.12 {
            walls |= 4;
        }
        if c[1] > 0.88 {
            walls |= 8;
        }
        push_pore(&mut net, walls, c, &mut rng);
    }
    let window = (n / 8).max(3);
    for a in 0..n {
        for _ in 0..deg / 2 {
            let b = rng.random_range(a.saturating_sub(window)..(a + window).min(n));
            if b != a {
                push_throat(&mut net, a as u32, b as u32, &mut rng);
            }
        }
    }
    // Sort pores spatially is unnecessary: edges between random pores make a random graph.
    net
}

fn push_pore(net: &mut PoreNetwork, walls: u8, c: [f64; 3], rng: &mut ChaCha8Rng) {
    let class = porestudy::network::classify(walls);
    let v = 0.5 + rng.random::<f64>();
    net.pore_vertices.push([0; 4]);
    net.pore_total_volume.push(v / 0.4);
    net.pore_volume.push(v);
    net.pore_center.push(c);
    net.pore_barycenter.push(c);
    net.pore_walls.push(walls);
    net.pore_class.push(class);
    net.pore_throats.push([u32::MAX; 4]);
}

fn push_throat(net: &mut PoreNetwork, a: u32, b: u32, rng: &mut ChaCha8Rng) {
    // 10 % of the throats take one of five shared values (ties); the rest are continuous.
    let pe = if rng.random::<f64>() < 0.1 {
        2.0 + rng.random_range(0..5) as f64
    } else {
        1.0 + 9.0 * rng.random::<f64>()
    };
    net.throat_pores.push([a, b]);
    net.throat_entry_pressure.push(pe);
    net.throat_entry_radius.push(1.0 / pe);
}

fn networks() -> Vec<(String, PoreNetwork)> {
    let mut v = Vec::new();
    for seed in 0..6u64 {
        for &(nx, ny, nz) in &[(3, 4, 3), (5, 6, 4), (7, 8, 6)] {
            for &keep in &[1.0, 0.75, 0.55] {
                v.push((
                    format!("lattice {nx}x{ny}x{nz} keep {keep} seed {seed}"),
                    lattice(nx, ny, nz, keep, seed),
                ));
            }
        }
        for &(n, deg) in &[(12, 4), (60, 4), (200, 6), (400, 4), (400, 3)] {
            v.push((
                format!("random n {n} deg {deg} seed {seed}"),
                random_graph(n, deg, 1000 + seed),
            ));
        }
    }
    v
}

fn spec(trapping: Trapping, cascade: Cascade, side: Side, schedule: Schedule) -> DrainageSpec {
    DrainageSpec {
        trapping,
        cascade,
        side,
        schedule,
        gamma: 1.0,
        d_mean: 1.0,
        pore_body_pressure: None,
    }
}

fn random_schedule(rng: &mut ChaCha8Rng, len: usize) -> Vec<f64> {
    let mut pc: Vec<f64> = (0..len).map(|_| 11.0 * rng.random::<f64>()).collect();
    pc.sort_by(f64::total_cmp);
    pc
}

// ---------------------------------------------------------------------------------------------
// Independent references (the obvious algorithms)
// ---------------------------------------------------------------------------------------------

struct Rules<'a> {
    net: &'a PoreNetwork,
    side: Side,
}

impl Rules<'_> {
    fn inert(&self, p: usize) -> bool {
        self.side == Side::Closed && self.net.pore_class[p] == PoreClass::Side
    }
    /// Can pore p ever turn NW?
    fn invadable(&self, p: usize) -> bool {
        matches!(
            self.net.pore_class[p],
            PoreClass::Interior | PoreClass::Side
        ) && !self.inert(p)
    }
    /// Throat t open to the NW phase.
    fn open(&self, t: usize) -> bool {
        let [a, b] = self.net.throat_pores[t];
        let (a, b) = (a as usize, b as usize);
        match self.side {
            Side::Open => true,
            Side::Closed => !self.inert(a) && !self.inert(b),
            Side::ClosedThroats => self.net.pore_walls[a] == 0 || self.net.pore_walls[b] == 0,
        }
    }
    fn nbrs(&self) -> Vec<Vec<(usize, usize)>> {
        let mut v = vec![Vec::new(); self.net.n_pores()];
        for (t, &[a, b]) in self.net.throat_pores.iter().enumerate() {
            v[a as usize].push((b as usize, t));
            v[b as usize].push((a as usize, t));
        }
        v
    }
    /// W pores (not NW, not inert, not trapped) reached from the W reservoir through W pores.
    fn w_connected(
        &self,
        nw: &[bool],
        trapped: &[bool],
        nbrs: &[Vec<(usize, usize)>],
    ) -> Vec<bool> {
        let n = self.net.n_pores();
        let mut seen = vec![false; n];
        let mut queue = VecDeque::new();
        for p in 0..n {
            if self.net.pore_class[p] == PoreClass::WReservoir {
                seen[p] = true;
                queue.push_back(p);
            }
        }
        while let Some(p) = queue.pop_front() {
            for &(q, _) in &nbrs[p] {
                let wet = !nw[q] && !trapped[q] && !self.inert(q);
                if !seen[q] && wet && self.net.pore_class[q] != PoreClass::NwReservoir {
                    seen[q] = true;
                    queue.push_back(q);
                }
            }
        }
        seen
    }
}

/// YADE per-step drainage, brute force: at each pc, cascade by queue until no change, then
/// flood from the W reservoir and trap every unreached W pore.
fn brute_per_step(
    net: &PoreNetwork,
    side: Side,
    trapping: Trapping,
    pcs: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let n = net.n_pores();
    let rules = Rules { net, side };
    let nbrs = rules.nbrs();
    let mut nw: Vec<bool> = net
        .pore_class
        .iter()
        .map(|c| *c == PoreClass::NwReservoir)
        .collect();
    let mut trapped = vec![false; n];
    let mut inv = vec![f64::INFINITY; n];
    let mut trap = vec![f64::INFINITY; n];
    for p in 0..n {
        if nw[p] {
            inv[p] = f64::NEG_INFINITY;
        }
    }
    for &pc in pcs {
        let mut queue: VecDeque<usize> = (0..n).filter(|&p| nw[p]).collect();
        while let Some(p) = queue.pop_front() {
            for &(q, t) in &nbrs[p] {
                let pe = net.throat_entry_pressure[t];
                if !nw[q] && !trapped[q] && rules.invadable(q) && rules.open(t) && pc > pe {
                    nw[q] = true;
                    inv[q] = pc;
                    queue.push_back(q);
                }
            }
        }
        if trapping == Trapping::With {
            let conn = rules.w_connected(&nw, &trapped, &nbrs);
            for p in 0..n {
                let w = !nw[p] && !trapped[p] && !rules.inert(p);
                if w && !conn[p] {
                    trapped[p] = true;
                    trap[p] = pc;
                }
            }
        }
    }
    (inv, trap)
}

/// Pore-by-pore invasion percolation (with or without trapping): always invade through the
/// open frontier throat of smallest (p_e, pore id); with trapping, flood from the W reservoir
/// before the first and after every invasion.
fn brute_ip(net: &PoreNetwork, side: Side, trapping: Trapping) -> (Vec<f64>, Vec<f64>) {
    let n = net.n_pores();
    let rules = Rules { net, side };
    let nbrs = rules.nbrs();
    let mut nw: Vec<bool> = net
        .pore_class
        .iter()
        .map(|c| *c == PoreClass::NwReservoir)
        .collect();
    let mut trapped = vec![false; n];
    let mut inv = vec![f64::INFINITY; n];
    let mut trap = vec![f64::INFINITY; n];
    for p in 0..n {
        if nw[p] {
            inv[p] = f64::NEG_INFINITY;
        }
    }
    let mut running = 0.0f64;
    let mut first = true;
    loop {
        if trapping == Trapping::With {
            let conn = rules.w_connected(&nw, &trapped, &nbrs);
            for p in 0..n {
                if !nw[p] && !trapped[p] && !rules.inert(p) && !conn[p] {
                    trapped[p] = true;
                    trap[p] = if first { 0.0 } else { running };
                }
            }
        }
        first = false;
        let mut best: Option<(f64, usize)> = None;
        for (t, &[a, b]) in net.throat_pores.iter().enumerate() {
            let pe = net.throat_entry_pressure[t];
            for (p, q) in [(a as usize, b as usize), (b as usize, a as usize)] {
                if nw[p] && !nw[q] && !trapped[q] && rules.invadable(q) && rules.open(t) {
                    let better = match best {
                        None => true,
                        Some((bp, bq)) => pe < bp || (pe == bp && q < bq),
                    };
                    if better {
                        best = Some((pe, q));
                    }
                }
            }
        }
        let Some((pe, q)) = best else { break };
        running = running.max(pe);
        nw[q] = true;
        inv[q] = running;
    }
    (inv, trap)
}

fn assert_same(name: &str, got: &Events, inv: &[f64], trap: &[f64]) {
    for p in 0..inv.len() {
        assert!(
            got.invaded_at[p] == inv[p] && got.trapped_at[p] == trap[p],
            "{name}: pore {p}: solve (invaded {}, trapped {}) vs reference (invaded {}, trapped {})",
            got.invaded_at[p],
            got.trapped_at[p],
            inv[p],
            trap[p]
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Agreement with the references
// ---------------------------------------------------------------------------------------------

#[test]
fn per_step_agrees_with_brute_force_pore_for_pore() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut n_trapped = 0;
    for (name, net) in networks() {
        for &trapping in &TRAPS {
            for &side in &SIDES {
                for pcs in [
                    random_schedule(&mut rng, 6),
                    random_schedule(&mut rng, 40),
                    vec![0.5, 3.0, 3.0, 5.0, 7.0, 12.0],
                ] {
                    let sp = spec(
                        trapping,
                        Cascade::PerStep,
                        side,
                        Schedule::Pascal(pcs.clone()),
                    );
                    let ev = solve(&net, &sp).unwrap();
                    let (inv, trap) = brute_per_step(&net, side, trapping, &pcs);
                    assert_same(
                        &format!("{name} {trapping:?} {side:?} {pcs:?}"),
                        &ev,
                        &inv,
                        &trap,
                    );
                    n_trapped += trap.iter().filter(|t| t.is_finite()).count();
                }
            }
        }
    }
    assert!(
        n_trapped > 1000,
        "the cases must exercise trapping ({n_trapped})"
    );
}

#[test]
fn continuous_agrees_with_pore_by_pore_invasion_percolation() {
    let mut n_trapped = 0;
    for (name, net) in networks().into_iter().filter(|(_, n)| n.n_pores() <= 250) {
        for &trapping in &TRAPS {
            for &side in &SIDES {
                let sp = spec(
                    trapping,
                    Cascade::Continuous,
                    side,
                    Schedule::Pascal(vec![1.0]),
                );
                let ev = solve(&net, &sp).unwrap();
                let (inv, trap) = brute_ip(&net, side, trapping);
                assert_same(&format!("{name} {trapping:?} {side:?}"), &ev, &inv, &trap);
                n_trapped += trap.iter().filter(|t| t.is_finite()).count();
            }
        }
    }
    assert!(
        n_trapped > 500,
        "the cases must exercise trapping ({n_trapped})"
    );
}

/// Pore states at every pc of a schedule.
fn states(ev: &Events, net: &PoreNetwork, pcs: &[f64]) -> Vec<Vec<PoreState>> {
    pcs.iter()
        .map(|&pc| (0..net.n_pores()).map(|p| ev.state(p, pc)).collect())
        .collect()
}

#[test]
fn fine_steps_converge_and_bracket_continuous() {
    for (name, net) in networks() {
        for &side in &SIDES {
            // Without trapping, PerStep and Continuous agree at every schedule pc.
            let coarse: Vec<f64> = (0..12).map(|k| k as f64).collect();
            let a = solve(
                &net,
                &spec(
                    Trapping::Without,
                    Cascade::PerStep,
                    side,
                    Schedule::Pascal(coarse.clone()),
                ),
            )
            .unwrap();
            let b = solve(
                &net,
                &spec(
                    Trapping::Without,
                    Cascade::Continuous,
                    side,
                    Schedule::Pascal(coarse.clone()),
                ),
            )
            .unwrap();
            assert_eq!(
                states(&a, &net, &coarse),
                states(&b, &net, &coarse),
                "{name}"
            );

            // With trapping: refining a schedule only adds trapping; the limit is reached once
            // every distinct p_e has its own step, and it traps no more than pore-by-pore IP.
            let mut pe: Vec<f64> = net.throat_entry_pressure.clone();
            pe.sort_by(f64::total_cmp);
            pe.dedup();
            // `fine` refines `coarse` (YADE traps after the cascade, so an initially
            // disconnected pore is invaded rather than trapped if the first step already
            // reaches it: only true refinements are comparable).
            let mut fine: Vec<f64> = pe.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
            fine.push(pe.last().unwrap() + 1.0);
            fine.extend_from_slice(&coarse);
            fine.sort_by(f64::total_cmp);
            let mut finer: Vec<f64> = fine.iter().flat_map(|&x| [x - 1e-9, x]).collect();
            finer.sort_by(f64::total_cmp);
            let run = |pcs: &[f64], c: Cascade| {
                solve(
                    &net,
                    &spec(Trapping::With, c, side, Schedule::Pascal(pcs.to_vec())),
                )
                .unwrap()
            };
            let (ec, ef, eff, ip) = (
                run(&coarse, Cascade::PerStep),
                run(&fine, Cascade::PerStep),
                run(&finer, Cascade::PerStep),
                run(&coarse, Cascade::Continuous),
            );
            let end = f64::INFINITY;
            for p in 0..net.n_pores() {
                let t = |e: &Events| e.trapped_at[p].is_finite();
                assert!(
                    !t(&ec) || t(&ef),
                    "{name} {side:?}: pore {p} trapped coarse, not fine"
                );
                assert!(
                    !t(&ef) || t(&ip),
                    "{name} {side:?}: pore {p} trapped fine, not IP"
                );
                assert_eq!(
                    ef.state(p, end),
                    eff.state(p, end),
                    "{name} {side:?}: fine limit not converged at pore {p}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Conservation and monotonicity; observables against direct sums
// ---------------------------------------------------------------------------------------------

#[test]
fn curve_conserves_volume_and_matches_direct_sums() {
    let pcs: Vec<f64> = (0..=24).map(|k| 0.5 * k as f64).collect();
    for (name, net) in networks().into_iter().step_by(3) {
        for &trapping in &TRAPS {
            for &side in &SIDES {
                for &cascade in &[Cascade::PerStep, Cascade::Continuous] {
                    let ev = solve(
                        &net,
                        &spec(trapping, cascade, side, Schedule::Pascal(pcs.clone())),
                    )
                    .unwrap();
                    let c = observe::curve(&net, &ev).unwrap();
                    let h = net.bbox.max[1] - net.bbox.min[1];
                    let mut prev_trapped: Vec<bool> = vec![false; net.n_pores()];
                    for (k, &pc) in pcs.iter().enumerate() {
                        let (mut w, mut nw, mut tot) = (0.0, 0.0, 0.0);
                        let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
                        let (mut ninv, mut ntrap) = (0, 0);
                        for p in 0..net.n_pores() {
                            let s = ev.state(p, pc);
                            let v = net.pore_volume[p];
                            if s == PoreState::NonWet {
                                ymin = ymin.min(net.pore_center[p][1]);
                                ymax = ymax.max(net.pore_center[p][1]);
                            }
                            let class = net.pore_class[p];
                            let res =
                                matches!(class, PoreClass::WReservoir | PoreClass::NwReservoir);
                            if !res && s == PoreState::NonWet {
                                ninv += 1;
                            }
                            if s == PoreState::Trapped {
                                ntrap += 1;
                                // Trapped pores stay trapped.
                            } else {
                                assert!(!prev_trapped[p], "{name}: trapped pore {p} changed state");
                            }
                            prev_trapped[p] = s == PoreState::Trapped;
                            if class == PoreClass::Interior {
                                tot += v;
                                match s {
                                    PoreState::NonWet => nw += v,
                                    _ => w += v,
                                }
                            }
                        }
                        assert!(
                            ((w + nw) - tot).abs() <= 1e-12 * tot,
                            "{name}: W + NW ≠ total"
                        );
                        assert!(
                            (c.sw[k] - w / tot).abs() < 1e-12,
                            "{name} step {k}: sw {} vs {}",
                            c.sw[k],
                            w / tot
                        );
                        assert_eq!(c.n_invaded[k], ninv, "{name} step {k}");
                        assert_eq!(c.n_trapped[k], ntrap, "{name} step {k}");
                        assert!(
                            (c.depth_norm[k] - (ymax - ymin) / h).abs() < 1e-12,
                            "{name} step {k}: depth"
                        );
                        if side == Side::Closed {
                            assert!(c.sw_with_side[k].is_nan());
                        }
                        if k > 0 {
                            assert!(c.sw[k] <= c.sw[k - 1] && c.n_trapped[k] >= c.n_trapped[k - 1]);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn without_trap_drains_everything_reachable() {
    // Full lattice: every pore reachable, so without trapping s_w → 0 once pc > max p_e.
    for seed in 0..5 {
        let net = lattice(6, 7, 5, 1.0, seed);
        for &side in &[Side::Open, Side::Closed, Side::ClosedThroats] {
            for &cascade in &[Cascade::PerStep, Cascade::Continuous] {
                let ev = solve(
                    &net,
                    &spec(
                        Trapping::Without,
                        cascade,
                        side,
                        Schedule::Pascal(vec![5.0, 10.5]),
                    ),
                )
                .unwrap();
                let c = observe::curve(&net, &ev).unwrap();
                assert_eq!(c.sw[1], 0.0, "{side:?} {cascade:?}");
                assert!(c.sw[0] > 0.0 && c.sw[0] < 1.0);
                let with = solve(
                    &net,
                    &spec(
                        Trapping::With,
                        cascade,
                        side,
                        Schedule::Pascal(vec![5.0, 10.5]),
                    ),
                )
                .unwrap();
                let cw = observe::curve(&net, &with).unwrap();
                assert!(cw.sw[1] >= c.sw[1]);
            }
        }
    }
}

#[test]
fn trapped_clusters_are_enclosed_and_keep_their_pressure() {
    for (name, net) in networks().into_iter().step_by(2) {
        for &side in &SIDES {
            let pcs: Vec<f64> = (0..=22).map(|k| 0.5 * k as f64).collect();
            let ev = solve(
                &net,
                &spec(
                    Trapping::With,
                    Cascade::PerStep,
                    side,
                    Schedule::Pascal(pcs),
                ),
            )
            .unwrap();
            let cl = observe::trapped_clusters(&net, &ev).unwrap();
            let n_tr = ev.trapped_at.iter().filter(|t| t.is_finite()).count();
            assert_eq!(cl.n_pores.iter().map(|&m| m as usize).sum::<usize>(), n_tr);
            for (t, &[a, b]) in net.throat_pores.iter().enumerate() {
                let (ca, cb) = (cl.pore_cluster[a as usize], cl.pore_cluster[b as usize]);
                let _ = t;
                if ca != u32::MAX && cb != u32::MAX {
                    let inert = |p: u32| {
                        side == Side::Closed && net.pore_class[p as usize] == PoreClass::Side
                    };
                    if !inert(a) && !inert(b) {
                        assert_eq!(
                            ca, cb,
                            "{name}: adjacent trapped pores in different clusters"
                        );
                    }
                }
                // A trapped pore's non-trapped W neighbours are impossible (it would be linked).
                for (p, q) in [(a, b), (b, a)] {
                    let (p, q) = (p as usize, q as usize);
                    let inert =
                        |x: usize| side == Side::Closed && net.pore_class[x] == PoreClass::Side;
                    if cl.pore_cluster[p] != u32::MAX && !inert(q) && !inert(p) {
                        let q_w =
                            ev.invaded_at[q] == f64::INFINITY && ev.trapped_at[q] == f64::INFINITY;
                        assert!(!q_w, "{name} {side:?}: trapped pore {p} touches W pore {q}");
                    }
                }
            }
            for i in 0..cl.cluster_id.len() {
                let members: Vec<usize> = (0..net.n_pores())
                    .filter(|&p| cl.pore_cluster[p] == i as u32)
                    .collect();
                let v: f64 = members.iter().map(|&p| net.pore_volume[p]).sum();
                assert!((v - cl.volume[i]).abs() < 1e-12 * v.max(1.0));
                for &p in &members {
                    assert_eq!(
                        ev.trapped_at[p], cl.trapped_at[i],
                        "{name}: one pressure per cluster"
                    );
                }
                assert!(cl.centroid_y[i] >= 0.0 && cl.centroid_y[i] <= 1.0);
            }
        }
    }
}

#[test]
fn layers_and_subdomains_match_direct_sums() {
    let net = random_graph(400, 4, 99);
    let pcs: Vec<f64> = (0..=20).map(|k| 0.55 * k as f64).collect();
    let ev = solve(
        &net,
        &spec(
            Trapping::With,
            Cascade::PerStep,
            Side::Open,
            Schedule::Pascal(pcs.clone()),
        ),
    )
    .unwrap();
    for include_side in [false, true] {
        let opts = observe::LayerOptions {
            n_layers: 7,
            include_side,
        };
        let l = observe::layers(&net, &ev, &opts).unwrap();
        assert_eq!(l.step.len(), 7 * pcs.len());
        let doms = vec![
            observe::Subdomain {
                center: [0.5, 0.5, 0.5],
                shape: observe::Shape::Cube { side: 0.6 },
            },
            observe::Subdomain {
                center: [0.3, 0.6, 0.4],
                shape: observe::Shape::Sphere { radius: 0.25 },
            },
        ];
        let s = observe::subdomains(&net, &ev, &doms, include_side).unwrap();
        let count = |p: usize| match net.pore_class[p] {
            PoreClass::Interior => true,
            PoreClass::Side => include_side,
            _ => false,
        };
        for (k, &pc) in pcs.iter().enumerate() {
            for i in 0..7 {
                let (lo, hi) = (i as f64 / 7.0, (i + 1) as f64 / 7.0);
                let in_layer =
                    |p: usize| count(p) && net.pore_center[p][1] > lo && net.pore_center[p][1] < hi;
                let (mut w, mut t, mut tt) = (0.0, 0.0, 0.0);
                for p in (0..net.n_pores()).filter(|&p| in_layer(p)) {
                    t += net.pore_volume[p];
                    tt += net.pore_total_volume[p];
                    if ev.state(p, pc) != PoreState::NonWet {
                        w += net.pore_volume[p];
                    }
                }
                let r = k * 7 + i;
                assert!((l.sw[r] - w / t).abs() < 1e-12 && (l.porosity[r] - t / tt).abs() < 1e-12);
                assert!((l.y_lo[r] - lo).abs() < 1e-12);
            }
            for (i, d) in doms.iter().enumerate() {
                let inside = |p: usize| {
                    let c = net.pore_center[p];
                    let dx: Vec<f64> = (0..3).map(|j| c[j] - d.center[j]).collect();
                    match d.shape {
                        observe::Shape::Cube { side } => dx.iter().all(|x| x.abs() < side / 2.0),
                        observe::Shape::Sphere { radius } => {
                            dx.iter().map(|x| x * x).sum::<f64>() <= radius * radius
                        }
                    }
                };
                let (mut w, mut t, mut m) = (0.0, 0.0, 0);
                for p in (0..net.n_pores()).filter(|&p| count(p) && inside(p)) {
                    t += net.pore_volume[p];
                    m += 1;
                    if ev.state(p, pc) != PoreState::NonWet {
                        w += net.pore_volume[p];
                    }
                }
                let r = k * doms.len() + i;
                assert!(m > 10 && s.n_pores[r] == m);
                assert!((s.sw[r] - w / t).abs() < 1e-12);
            }
        }
    }
    assert_eq!(observe::lattice_centers(&net.bbox, 4).len(), 64);
    assert_eq!(
        observe::lattice_centers(&net.bbox, 4)[0],
        [0.125, 0.125, 0.125]
    );
}

#[test]
fn vtk_export_lists_every_pore_state() {
    let net = lattice(4, 5, 4, 0.8, 3);
    let ev = solve(
        &net,
        &spec(
            Trapping::With,
            Cascade::PerStep,
            Side::Open,
            Schedule::Pascal(vec![4.0, 8.0]),
        ),
    )
    .unwrap();
    let mut buf = Vec::new();
    observe::vtk::write_vtk(&mut buf, &net, &ev, 8.0).unwrap();
    let s = String::from_utf8(buf).unwrap();
    assert!(s.starts_with("# vtk DataFile Version 3.0\n"));
    assert!(!s.contains("inf") && !s.contains("NaN"));
    let n = net.n_pores();
    let state_block: Vec<&str> = s
        .split("SCALARS state int 1\nLOOKUP_TABLE default\n")
        .nth(1)
        .unwrap()
        .lines()
        .take(n)
        .collect();
    for (p, line) in state_block.iter().enumerate() {
        assert_eq!(line.parse::<u8>().unwrap(), ev.state(p, 8.0) as u8);
    }
    assert_eq!(s.lines().count(), 5 + n + 1 + n + 1 + n + 1 + 5 * (2 + n));
}

#[test]
fn invalid_input_gives_typed_errors() {
    let mut net = lattice(3, 3, 3, 1.0, 1);
    let ok = spec(
        Trapping::With,
        Cascade::PerStep,
        Side::Open,
        Schedule::Pascal(vec![1.0, 2.0]),
    );
    assert!(solve(&net, &ok).is_ok());
    let bad = spec(
        Trapping::With,
        Cascade::PerStep,
        Side::Open,
        Schedule::Pascal(vec![2.0, 1.0]),
    );
    assert!(matches!(
        solve(&net, &bad),
        Err(DrainageError::DecreasingSchedule { index: 1, .. })
    ));
    let empty = spec(
        Trapping::With,
        Cascade::PerStep,
        Side::Open,
        Schedule::Pascal(vec![]),
    );
    assert_eq!(solve(&net, &empty), Err(DrainageError::EmptySchedule));
    let mut g = ok.clone();
    g.gamma = f64::NAN;
    assert!(matches!(
        solve(&net, &g),
        Err(DrainageError::NonPositive { .. })
    ));
    net.throat_pores[0] = [0, 10_000];
    assert!(matches!(
        solve(&net, &ok),
        Err(DrainageError::ThroatPore { throat: 0, .. })
    ));
    net.throat_pores[0] = [0, 1];
    net.pore_volume.pop();
    assert!(matches!(
        solve(&net, &ok),
        Err(DrainageError::ColumnLength {
            column: "pore_volume",
            ..
        })
    ));
}

#[test]
fn normalised_schedule_is_yades() {
    let s = Schedule::yade_fixture()
        .resolve(0.0728, 7.021327183645993e-4)
        .unwrap();
    assert_eq!(s.len(), 201);
    assert_eq!(s.pc_norm[0], 1e-5);
    assert_eq!(s.pc_norm[200], 25.0);
    assert!((s.pc[1] - 12.960513).abs() < 1e-5, "{}", s.pc[1]); // fixture row 1
}

// ---------------------------------------------------------------------------------------------
// YADE 2023.02a on YADE's own networks (fixtures/yade/cells_N*_trap_open_final.csv: cells,
// neighbours, throat radii, pore volumes exactly as YADE built them), so these tests check the
// drainage algorithm independently of our network build.
// ---------------------------------------------------------------------------------------------

const FIX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/yade/");
const GAMMA: f64 = 0.0728;

fn read_csv(name: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(format!("{FIX}{name}")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (head, rows)
}

fn col(head: &[String], name: &str) -> usize {
    head.iter().position(|h| h == name).unwrap()
}

fn json_number(name: &str, key: &str) -> f64 {
    let text = std::fs::read_to_string(format!("{FIX}{name}")).unwrap();
    let i = text.find(&format!("\"{key}\"")).unwrap();
    let rest = &text[i + key.len() + 2..];
    let rest = rest[rest.find(':').unwrap() + 1..].trim_start();
    let end = rest.find([',', '\n', '}']).unwrap();
    rest[..end].trim().parse().unwrap()
}

/// Solve a 3×3 system by Gaussian elimination with partial pivoting.
fn solve3(mut a: [[f64; 4]; 3]) -> [f64; 3] {
    for c in 0..3 {
        let piv = (c..3)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, piv);
        for r in 0..3 {
            if r != c {
                let f = a[r][c] / a[c][c];
                for k in c..4 {
                    a[r][k] -= f * a[c][k];
                }
            }
        }
    }
    [a[0][3] / a[0][0], a[1][3] / a[1][1], a[2][3] / a[2][2]]
}

/// YADE's network from the cells file, with power centres computed from the packing (walls as
/// planes: the limit of YADE's huge wall spheres puts wall-cell centres on the wall planes).
fn yade_network(n: usize) -> (PoreNetwork, Vec<Vec<String>>, Vec<String>) {
    let packing = std::fs::read_to_string(format!("{FIX}packing_N{n}.txt")).unwrap();
    let mut lines = packing.lines();
    let header = lines.next().unwrap();
    let field = |k: &str| -> f64 {
        let i = header.find(&format!("{k}=")).unwrap() + k.len() + 1;
        header[i..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let bbox = Aabb::new(
        [field("xmin"), field("ymin"), field("zmin")],
        [field("xmax"), field("ymax"), field("zmax")],
    );
    let spheres: Vec<[f64; 4]> = lines
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect();
    let (head, rows) = read_csv(&format!("cells_N{n}_trap_open_final.csv"));
    let c = |name: &str| col(&head, name);
    let n_cells = rows.len();
    let verts: Vec<[u32; 4]> = rows
        .iter()
        .map(|r| [0, 1, 2, 3].map(|i| r[c(&format!("v{i}"))].parse().unwrap()))
        .collect();
    let mut net = PoreNetwork {
        bbox,
        n_spheres: spheres.len(),
        ..Default::default()
    };
    for (ci, r) in rows.iter().enumerate() {
        let v = verts[ci];
        let mut walls = 0u8;
        let mut eqs: Vec<[f64; 4]> = Vec::new();
        let mut real: Vec<[f64; 4]> = Vec::new();
        for &id in &v {
            if id < 6 {
                walls |= 1 << id;
                let axis = (id / 2) as usize;
                let w = if id % 2 == 0 {
                    bbox.min[axis]
                } else {
                    bbox.max[axis]
                };
                let mut e = [0.0; 4];
                e[axis] = 1.0;
                e[3] = w;
                eqs.push(e);
            } else {
                real.push(spheres[id as usize - 6]);
            }
        }
        let pw = |s: &[f64; 4]| s[0] * s[0] + s[1] * s[1] + s[2] * s[2] - s[3] * s[3];
        for s in &real[1..] {
            let s0 = real[0];
            eqs.push([
                2.0 * (s[0] - s0[0]),
                2.0 * (s[1] - s0[1]),
                2.0 * (s[2] - s0[2]),
                pw(s) - pw(&s0),
            ]);
        }
        let center = solve3([eqs[0], eqs[1], eqs[2]]);
        let class = if walls & 8 != 0 {
            PoreClass::NwReservoir
        } else if walls & 4 != 0 {
            PoreClass::WReservoir
        } else if walls != 0 {
            PoreClass::Side
        } else {
            PoreClass::Interior
        };
        let vol: f64 = r[c("pore_volume")].parse().unwrap();
        net.pore_vertices.push(v);
        net.pore_volume.push(vol);
        net.pore_total_volume.push(vol);
        net.pore_center.push(center);
        net.pore_barycenter.push(center);
        net.pore_walls.push(walls);
        net.pore_class.push(class);
        net.pore_throats.push([u32::MAX; 4]);
    }
    for (ci, r) in rows.iter().enumerate() {
        for j in 0..4 {
            let m: u64 = r[c(&format!("n{j}"))].parse().unwrap();
            if m as usize >= n_cells || m as usize <= ci {
                continue;
            }
            let m = m as usize;
            // Skip uninitialised ids on hull facets: the neighbour must share the facet.
            let facet: Vec<u32> = (0..4).filter(|&i| i != j).map(|i| verts[ci][i]).collect();
            if !facet.iter().all(|x| verts[m].contains(x)) {
                continue;
            }
            let rt: f64 = r[c(&format!("throat_r{j}"))].parse().unwrap();
            let t = net.throat_pores.len() as u32;
            net.throat_pores.push([ci as u32, m as u32]);
            net.throat_entry_radius.push(rt);
            // p_e = γ/r_t (thesis eq. 3.10); r_t ≤ 0 marks a closed facet in YADE.
            net.throat_entry_pressure
                .push(if rt > 0.0 { GAMMA / rt } else { f64::INFINITY });
            net.pore_throats[ci][j] = t;
        }
    }
    (net, rows, head)
}

struct YadeCase {
    n: usize,
    run: &'static str,
    trapping: Trapping,
    side: Side,
}

/// The YADE fixture runs compared below: (N, run name, trapping, side).
const YADE_CASES: [YadeCase; 6] = [
    YadeCase {
        n: 400,
        run: "trap_open",
        trapping: Trapping::With,
        side: Side::Open,
    },
    YadeCase {
        n: 1000,
        run: "trap_open",
        trapping: Trapping::With,
        side: Side::Open,
    },
    YadeCase {
        n: 1000,
        run: "notrap_open",
        trapping: Trapping::Without,
        side: Side::Open,
    },
    YadeCase {
        n: 1000,
        run: "trap_closed",
        trapping: Trapping::With,
        side: Side::ClosedThroats,
    },
    YadeCase {
        n: 1000,
        run: "notrap_closed",
        trapping: Trapping::Without,
        side: Side::ClosedThroats,
    },
    YadeCase {
        n: 4000,
        run: "trap_open",
        trapping: Trapping::With,
        side: Side::Open,
    },
];

/// γ/R_body per cell from YADE's cells file (its pore-body criterion).
fn yade_body_pressure(rows: &[Vec<String>], head: &[String]) -> Vec<f64> {
    rows.iter()
        .map(|r| {
            let rb: f64 = r[col(head, "body_r")].parse().unwrap();
            if rb > 0.0 {
                GAMMA / rb
            } else {
                f64::NAN
            }
        })
        .collect()
}

fn check_yade(
    case: &YadeCase,
    net: &PoreNetwork,
    body: Option<Vec<f64>>,
    tol_sw: f64,
) -> (f64, f64) {
    let file = format!("drainage_N{}_{}.csv", case.n, case.run);
    let (head, rows) = read_csv(&file);
    let d_mean = json_number(&format!("{file}.json"), "mean_diameter_number");
    let mut sp = DrainageSpec::yade(case.trapping, case.side, d_mean);
    sp.pore_body_pressure = body;
    let ev = solve(net, &sp).unwrap();
    let c = observe::curve(net, &ev).unwrap();
    assert_eq!(rows.len(), c.sw.len());
    let h = net.bbox.max[1] - net.bbox.min[1];
    let (mut worst_sw, mut worst_depth) = (0.0f64, 0.0f64);
    for (k, r) in rows.iter().enumerate() {
        let pc: f64 = r[col(&head, "pc")].parse().unwrap();
        assert!(
            (pc - c.pc[k]).abs() <= 1e-6 * pc.max(1.0),
            "{file} step {k}: pc {pc} vs {}",
            c.pc[k]
        );
        let sw: f64 = r[col(&head, "sw")].parse().unwrap();
        worst_sw = worst_sw.max((sw - c.sw[k]).abs());
        if case.side == Side::Open {
            let s2: f64 = r[col(&head, "sw_incl_side")].parse().unwrap();
            worst_sw = worst_sw.max((s2 - c.sw_with_side[k]).abs());
        }
        let depth: f64 = r[col(&head, "invade_depth")].parse().unwrap();
        worst_depth = worst_depth.max((depth / h - c.depth_norm[k]).abs());
    }
    let tol_depth = d_mean / h; // one pore size
    assert!(
        worst_sw <= tol_sw,
        "{file}: worst |Δsw| = {worst_sw} > {tol_sw}"
    );
    assert!(
        worst_depth <= tol_depth,
        "{file}: worst |ΔD*| = {worst_depth} > {tol_depth}"
    );
    (worst_sw, worst_depth)
}

#[test]
fn yade_curves_on_yades_networks() {
    // YADE's own network dumps exist for N = 400 and 1000.
    let cases: Vec<&YadeCase> = YADE_CASES.iter().filter(|c| c.n <= 1000).collect();
    let (n400, r400, h400) = yade_network(400);
    let (n1000, r1000, h1000) = yade_network(1000);
    for case in &cases {
        let (net, body) = if case.n == 400 {
            (&n400, yade_body_pressure(&r400, &h400))
        } else {
            (&n1000, yade_body_pressure(&r1000, &h1000))
        };
        // Default (no pore-body criterion): within 0.002 at every step.
        let (sw, d) = check_yade(case, net, None, 0.002);
        eprintln!(
            "N{} {}: worst |Δsw| {sw:.2e}, worst |ΔD*| {d:.2e}",
            case.n, case.run
        );
        // With YADE's γ/R_body criterion: equal to YADE's printed 8 decimals.
        let (sw, _) = check_yade(case, net, Some(body), 1e-8);
        eprintln!("  with pore-body criterion: worst |Δsw| {sw:.2e}");
    }
}

#[test]
fn yade_final_pore_states_on_yades_networks() {
    for n in [400, 1000] {
        let (net, rows, head) = yade_network(n);
        let d_mean = json_number(
            &format!("drainage_N{n}_trap_open.csv.json"),
            "mean_diameter_number",
        );
        let ev = solve(
            &net,
            &DrainageSpec::yade(Trapping::With, Side::Open, d_mean),
        )
        .unwrap();
        let last = *ev.schedule.pc.last().unwrap();
        let mut mismatches = 0;
        for (p, r) in rows.iter().enumerate() {
            let sat: f64 = r[col(&head, "saturation")].parse().unwrap();
            let trap: u8 = r[col(&head, "is_trap_w")].parse().unwrap();
            let s = ev.state(p, last);
            let ours_sat = if s == PoreState::NonWet { 0.0 } else { 1.0 };
            let ours_trap = u8::from(s == PoreState::Trapped);
            if ours_sat != sat || ours_trap != trap {
                mismatches += 1;
            }
        }
        assert_eq!(
            mismatches,
            0,
            "N{n}: {mismatches} of {} pores differ from YADE's final state",
            rows.len()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// YADE 2023.02a against our own network build (network::build on the fixture packings, walls at
// the file's box, inscribed-circle wall throats, YADE's MS-P bisection).
// ---------------------------------------------------------------------------------------------

fn built_network(n: usize) -> PoreNetwork {
    use porestudy::network::{self, MspSolver, NetworkOptions, WallPlacement, WallThroat};
    let packing =
        porestudy::packing::io::read(std::path::Path::new(&format!("{FIX}packing_N{n}.txt")))
            .unwrap();
    let opts = NetworkOptions {
        wall_throat: WallThroat::Inscribed,
        walls: WallPlacement::FileBox,
        gamma: GAMMA,
        msp_solver: MspSolver::YadeBisection,
    };
    network::build(&packing, &opts).unwrap()
}

#[test]
fn yade_curves_on_our_networks() {
    let cases = YADE_CASES;
    let mut nets: Vec<(usize, PoreNetwork)> = Vec::new();
    for case in &cases {
        if !nets.iter().any(|(n, _)| *n == case.n) {
            nets.push((case.n, built_network(case.n)));
        }
        let net = &nets.iter().find(|(n, _)| *n == case.n).unwrap().1;
        let file = format!("drainage_N{}_{}.csv", case.n, case.run);
        let d_mean = json_number(&format!("{file}.json"), "mean_diameter_number");
        assert!(
            (net.d_mean - d_mean).abs() < 1e-9 * d_mean,
            "number-mean diameter"
        );
        let (sw, d) = check_yade(case, net, None, 0.002);
        eprintln!(
            "built N{} {}: worst |Δsw| {sw:.2e}, worst |ΔD*| {d:.2e}",
            case.n, case.run
        );
    }
}
