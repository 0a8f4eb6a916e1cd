//! The quasi-static factor of the oedometer (mechanics::dem::quasi_static, dem.md §15.3):
//! the nested-dissection ordering (default) and faer's AMD give the same increments to
//! rounding, and a batched solve equals the single solves, on YADE's consolidated 1000-sphere
//! state (tests/fixtures/yade-mech).

mod common;
use porestudy::mechanics::dem::quasi_static::{Increment, QsParams, QuasiStatic};
use porestudy::mechanics::dem::stiffness::FactorOrdering;
use porestudy::mechanics::dem::{DemState, V3};

/// Loads carried by the network: the top wall pushed down by (j + 1)·1e-3 of its stress
/// (a load −Δσ·A along +y on its DOF, quasi_static.rs), plus
/// `j`-dependent downward forces on the spheres with at least four contacts (rattlers would
/// respond through the 1e-10 shift only, decision D6).
fn loads(st: &DemState, cases: usize) -> Vec<(Vec<V3>, f64)> {
    let n = st.spheres.len();
    let mut z = vec![0usize; n];
    for c in &st.contacts {
        z[c.id2 as usize - 6] += 1;
        if c.id1 >= 6 {
            z[c.id1 as usize - 6] += 1;
        }
    }
    let f0 = 1e-3 * st.wall_stress_estimate();
    (0..cases)
        .map(|j| {
            let f = (0..n)
                .map(|k| {
                    if z[k] >= 4 {
                        V3::new(0.0, -f0 * 1e-6 * (1 + (k + j) % 5) as f64, 0.0)
                    } else {
                        V3::zeros()
                    }
                })
                .collect();
            (f, -f0 * st.wall_area(3) * (j as f64 + 1.0))
        })
        .collect()
}

trait StressEstimate {
    fn wall_stress_estimate(&self) -> f64;
}
impl StressEstimate for DemState {
    /// |σ| of the top wall from its contacts (Pa).
    fn wall_stress_estimate(&self) -> f64 {
        let f: f64 = self
            .contacts
            .iter()
            .filter(|c| c.id1 == 3)
            .map(|c| c.fn_.norm())
            .sum();
        f / self.wall_area(3)
    }
}

/// max |a − b| / max |a| over the contact force increments and the wall displacement.
fn rel_diff(a: &Increment, b: &Increment) -> (f64, f64) {
    let fmax = a.dforce.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let df = a
        .dforce
        .iter()
        .zip(&b.dforce)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
        / fmax;
    let dw = (a.du_wall - b.du_wall).abs() / a.du_wall.abs();
    (df, dw)
}

#[test]
fn orderings_agree_and_batched_solves_equal_single_solves() {
    let st = common::yade_oedometer_state();
    let cases = loads(&st, 5);
    let nd = QuasiStatic::new(&st, Some(3)).unwrap();
    let amd = QuasiStatic::with_params(
        &st,
        Some(3),
        QsParams {
            ordering: FactorOrdering::Amd,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(nd.nnz, amd.nnz, "same K");
    let refs: Vec<(&[V3], f64)> = cases.iter().map(|(f, w)| (f.as_slice(), *w)).collect();
    let batch = nd.solve_batch(&refs);
    assert_eq!(batch.len(), cases.len());
    for (j, (f, w)) in cases.iter().enumerate() {
        let one = nd.solve(f, *w);
        let other = amd.solve(f, *w);
        assert!(
            one.du_wall < 0.0,
            "the top wall moves down: {}",
            one.du_wall
        );
        let (df, dw) = rel_diff(&one, &batch[j]);
        let (gf, gw) = rel_diff(&one, &other);
        eprintln!("case {j}: batch vs single {df:.1e} {dw:.1e}; ND vs AMD {gf:.1e} {gw:.1e}");
        // Same factor, same right-hand side: only the blocking of the triangular solves
        // differs (measured ≈ 1e-17).
        assert!(
            df < 1e-12 && dw < 1e-12,
            "case {j}: batch vs single {df:e} {dw:e}"
        );
        let (df, dw) = rel_diff(&one, &other);
        // Another elimination order: rounding amplified by the conditioning of K on the
        // loaded backbone (measured ≈ 1.5e-14; rattlers, whose response only the 1e-10 shift
        // fixes, are not loaded).
        assert!(
            df < 1e-10 && dw < 1e-10,
            "case {j}: ND vs AMD {df:e} {dw:e}"
        );
    }
}
