//! Seating of loads the frozen contact network cannot carry (quasi-static mode of the
//! oedometer, issue 14).
//!
//! A rattler (a sphere without contacts) or a sphere whose contacts leave a mechanism gets a
//! fluid force in the coupled run; the elastic solve of [`super::quasi_static`] absorbs that
//! load in its zero-mode regularisation, so the skeleton never feels it. In YADE's explicit
//! run the sphere moves until it touches its neighbours and the load reaches the skeleton
//! through the new contacts (the YADE fixture's contact χ^m carries it:
//! tests/oedometer_yade.rs). Here the residual r that the network cannot hold is *seated*:
//! it is carried by three normal-only contacts with nearby bodies (spheres of the skeleton or
//! walls) in the direction the sphere would move, Σ λ_j n̂_j = r with λ_j ≥ 0 — the static
//! state of a sphere that has dropped onto three neighbours (thesis §4.1.2 small-strain
//! assumption: the gap closure itself is not modelled, the positions stay the reference
//! ones). Normal forces pass through both centres, so no torque is added.
//!
//! Of all triples of candidates (gap below the skin, n̂ ahead of r, else within 120° of it;
//! Σλ ≤ 4|r|) the one with λ ≥ 0 and the
//! smallest sum of gaps is used; candidates are tried in (gap, body id) order, so the choice
//! is deterministic.

use super::detect::candidate_keys;
use super::quasi_static::Increment;
use super::state::{DemState, N_WALLS};
use super::V3;
use nalgebra::{Matrix3, Vector3};

/// Largest number of candidates per sphere in the triple search (C(12, 3) = 220 triples).
const MAX_CANDIDATES: usize = 12;

/// A candidate seat of a sphere: body id (YADE numbering), unit vector from the sphere's
/// centre toward the body, surface gap.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    body: u32,
    normal: V3,
    gap: f64,
}

/// A seat contact: sphere `sphere` (index) presses on body `body` (YADE id) along `normal`
/// (unit, from the sphere toward the body) with the compressive force `lambda` ≥ 0 (N); the
/// body gets +λ·n̂, the sphere −λ·n̂, at `point` on the sphere's surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seat {
    pub sphere: usize,
    pub body: u32,
    pub normal: V3,
    pub lambda: f64,
    pub point: V3,
}

/// Seat candidates of every sphere of a reference state.
pub struct Seats {
    cand: Vec<Vec<Candidate>>,
    skin: f64,
}

impl Seats {
    /// Candidates within a surface gap of `skin` (m) of each sphere: spheres and walls.
    pub fn new(state: &DemState, skin: f64) -> Self {
        let s = &state.spheres;
        let mut cand = vec![Vec::new(); s.len()];
        for (a, b) in candidate_keys(&state.walls, s, skin) {
            let k2 = b as usize - N_WALLS;
            if (a as usize) < N_WALLS {
                let w = &state.walls[a as usize];
                let n = -w.inward_normal();
                let gap = (w.pos - s.pos[k2][w.axis]).abs() - s.radius[k2];
                cand[k2].push(Candidate {
                    body: a,
                    normal: n,
                    gap,
                });
            } else {
                let k1 = a as usize - N_WALLS;
                let d = s.pos[k2] - s.pos[k1];
                let dist = d.norm();
                if dist <= 0.0 {
                    continue;
                }
                let gap = dist - s.radius[k1] - s.radius[k2];
                cand[k1].push(Candidate {
                    body: b,
                    normal: d / dist,
                    gap,
                });
                cand[k2].push(Candidate {
                    body: a,
                    normal: -d / dist,
                    gap,
                });
            }
        }
        for c in &mut cand {
            c.sort_by(|x, y| x.gap.total_cmp(&y.gap).then(x.body.cmp(&y.body)));
        }
        Seats { cand, skin }
    }

    /// Seats the residual `r` of sphere `k`: three seats with Σ λ n̂ = r, λ ≥ 0, avoiding the
    /// spheres flagged in `exclude` (indices); `None` when no triple of candidates holds r.
    /// Candidates within a gap of skin/3 are tried first, then 2·skin/3, then the whole skin
    /// (a sphere pushed along a frictionless wall slides to farther neighbours).
    pub fn seat(&self, state: &DemState, k: usize, r: &V3, exclude: &[bool]) -> Option<[Seat; 3]> {
        // Seats ahead of the motion (n̂·r > 0) first; then within 120° of r (a sphere that
        // slides along a frictionless wall or a neighbour).
        [0.0, -0.5].into_iter().find_map(|cos_min| {
            (1..=3).find_map(|i| {
                self.seat_within(state, k, r, exclude, self.skin * i as f64 / 3.0, cos_min)
            })
        })
    }

    fn seat_within(
        &self,
        state: &DemState,
        k: usize,
        r: &V3,
        exclude: &[bool],
        max_gap: f64,
        cos_min: f64,
    ) -> Option<[Seat; 3]> {
        let usable: Vec<&Candidate> = self.cand[k]
            .iter()
            .filter(|c| {
                c.gap <= max_gap
                    && c.normal.dot(r) > cos_min * r.norm()
                    && ((c.body as usize) < N_WALLS || !exclude[c.body as usize - N_WALLS])
            })
            .take(MAX_CANDIDATES)
            .collect();
        let m = usable.len();
        let mut best: Option<(f64, [usize; 3], Vector3<f64>)> = None;
        for a in 0..m {
            for b in a + 1..m {
                for c in b + 1..m {
                    let score = usable[a].gap + usable[b].gap + usable[c].gap;
                    if best.as_ref().is_some_and(|(s, _, _)| *s <= score) {
                        continue;
                    }
                    let n = Matrix3::from_columns(&[
                        usable[a].normal,
                        usable[b].normal,
                        usable[c].normal,
                    ]);
                    if n.determinant().abs() < 1e-6 {
                        continue; // nearly coplanar normals: no cone
                    }
                    let Some(inv) = n.try_inverse() else {
                        continue;
                    };
                    let lam = inv * r;
                    // λ ≥ 0 (compressive seats) and no large cancelling pair: Σλ ≤ 4|r|.
                    if lam.iter().all(|&l| l >= 0.0) && lam.sum() <= 4.0 * r.norm() {
                        best = Some((score, [a, b, c], lam));
                    }
                }
            }
        }
        let (_, idx, lam) = best?;
        let (x, rad) = (state.spheres.pos[k], state.spheres.radius[k]);
        Some(std::array::from_fn(|j| {
            let c = usable[idx[j]];
            Seat {
                sphere: k,
                body: c.body,
                normal: c.normal,
                lambda: lam[j],
                point: x + rad * c.normal,
            }
        }))
    }
}

/// Net force on every sphere after an increment: the load `df` plus the contact force
/// changes (the part of the load the network did not carry; dem.md §15.3 zero modes).
pub fn residuals(state: &DemState, sol: &Increment, df: &[V3]) -> Vec<V3> {
    let mut r = df.to_vec();
    for (c, d) in state.contacts.iter().zip(&sol.dforce) {
        r[c.id2 as usize - N_WALLS] += d;
        if (c.id1 as usize) >= N_WALLS {
            r[c.id1 as usize - N_WALLS] -= d;
        }
    }
    r
}
