//! Bridge solver against analytic and published limits (issue 15 "Checked by"): the
//! small-volume contact limit F → 2πγR* cos θ, R1 ↔ R2 symmetry, Willett et al. (2000)'s
//! closed form, Lian et al. (1993) and Willett eq. 15 rupture distances, the first-integral
//! identity of eq. 7.4, overlap treated as contact, and the constant-volume branch outlasting
//! the fixed-pressure one (research/pendular.md §1).

use porestudy::pendular::closed_form::{lian_rupture, willett_force, willett_rupture};
use porestudy::pendular::shoot::{force_at_contact2, shoot};
use porestudy::pendular::{rupture_pc, rupture_volume, solve_pc, solve_volume, Pair};
use std::f64::consts::PI;

fn pair(r1: f64, r2: f64, gap: f64, theta_deg: f64) -> Pair {
    Pair {
        r1,
        r2,
        gap,
        theta: theta_deg.to_radians(),
        gamma: 1.0,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Contact bridges at growing pc have V → 0; F is quadratic in V^{1/4} near 0 (research
/// note §7: 1 − F/(2πγR) ≈ 0.35 V*^{1/4}); extrapolate to V = 0.
#[test]
fn small_volume_contact_force_tends_to_2_pi_gamma_rstar_cos_theta() {
    for &(r1, r2) in &[(1.0, 1.0), (1.0, 2.0), (1.5, 0.5), (1.0, 3.0)] {
        for &th in &[0.0f64, 20.0, 40.0] {
            let rstar = 2.0 * r1 * r2 / (r1 + r2);
            let limit = 2.0 * PI * rstar * th.to_radians().cos();
            let pts: Vec<(f64, f64)> = [4e3, 1.6e4, 6.4e4]
                .iter()
                .map(|&pc| {
                    let b = solve_pc(&pair(r1, r2, 0.0, th), pc).expect("contact bridge");
                    (b.volume.powf(0.25), b.force / limit)
                })
                .collect();
            // Quadratic through the three points, evaluated at x = 0 (Lagrange).
            let [(x0, y0), (x1, y1), (x2, y2)] = [pts[0], pts[1], pts[2]];
            let f0 = y0 * x1 * x2 / ((x0 - x1) * (x0 - x2))
                + y1 * x0 * x2 / ((x1 - x0) * (x1 - x2))
                + y2 * x0 * x1 / ((x2 - x0) * (x2 - x1));
            eprintln!("R1={r1} R2={r2} θ={th}: F(V→0)/(2πγR* cos θ) = {f0:.9} (raw {y2:.6})");
            assert!((f0 - 1.0).abs() < 2e-5, "extrapolated {f0}");
            // And the raw value is below the limit and approaching it.
            assert!(y0 < y1 && y1 < y2 && y2 < 1.0, "{pts:?}");
        }
    }
}

#[test]
fn swapping_the_spheres_changes_nothing_but_the_angle_labels() {
    let mut worst: f64 = 0.0;
    for &(r1, r2) in &[(1.0, 2.33), (1.0, 3.0), (2.0, 1.0)] {
        for &th in &[0.0, 20.0] {
            for &pc in &[0.5, 4.0, 64.0] {
                let d_r = rupture_pc(&pair(r1, r2, 0.0, th), pc).unwrap();
                for &s in &[0.0, 0.5, 0.95] {
                    let a = solve_pc(&pair(r1, r2, s * d_r, th), pc).unwrap();
                    let b = solve_pc(&pair(r2, r1, s * d_r, th), pc).unwrap();
                    for (x, y) in [
                        (a.force, b.force),
                        (a.volume, b.volume),
                        (a.delta1, b.delta2),
                        (a.delta2, b.delta1),
                        (a.rupture_distance, b.rupture_distance),
                        (a.area, b.area),
                    ] {
                        worst = worst.max(rel(x, y));
                    }
                }
            }
            let v = 1e-2 * r1.min(r2).powi(3);
            let d_r = rupture_volume(&pair(r1, r2, 0.0, th), v).unwrap();
            for &s in &[0.0, 0.6, 0.99] {
                let a = solve_volume(&pair(r1, r2, s * d_r, th), v).unwrap();
                let b = solve_volume(&pair(r2, r1, s * d_r, th), v).unwrap();
                for (x, y) in [
                    (a.force, b.force),
                    (a.pc, b.pc),
                    (a.delta1, b.delta2),
                    (a.rupture_distance, b.rupture_distance),
                ] {
                    worst = worst.max(rel(x, y));
                }
            }
        }
    }
    eprintln!("worst R1↔R2 asymmetry {worst:.2e}");
    assert!(worst < 1e-7, "asymmetry {worst}");
}

/// Willett et al. (2000) numerical fit, equal spheres; the oracle measured ≤ 2.8 % for
/// D ≤ D_rupt/2 (research note §6.1), the paper's fit is quoted at a few per cent.
#[test]
fn force_agrees_with_willett_2000_closed_form() {
    let mut worst: f64 = 0.0;
    for &v in &[1e-4, 1e-3, 1e-2, 5e-2] {
        for &th in &[0.0, 20.0] {
            let d_r = rupture_volume(&pair(1.0, 1.0, 0.0, th), v).unwrap();
            for k in 0..=5 {
                let d = 0.1 * k as f64 * d_r;
                let b = solve_volume(&pair(1.0, 1.0, d, th), v).unwrap();
                let w = willett_force(1.0, v, 1.0, th.to_radians(), d);
                let e = rel(b.force, w);
                worst = worst.max(e);
                assert!(e < 0.03, "V={v} θ={th} D={d}: F={} Willett={w}", b.force);
            }
        }
    }
    eprintln!("worst |F/F_Willett − 1| for D ≤ D_rupt/2: {worst:.4}");
    assert!(
        worst > 1e-4,
        "a closed form cannot match to {worst}: is the test comparing itself?"
    );
}

#[test]
fn rupture_distance_agrees_with_lian_1993_and_willett_eq15() {
    let (mut wl, mut ww): (f64, f64) = (0.0, 0.0);
    for &(r1, r2) in &[(1.0, 1.0), (1.0, 2.0)] {
        for &v in &[1e-5, 1e-4, 1e-3, 1e-2, 1e-1] {
            let d = rupture_volume(&pair(r1, r2, 0.0, 0.0), v).unwrap();
            let el = rel(d, lian_rupture(v, 0.0));
            let rh = 2.0 * r1 * r2 / (r1 + r2);
            let ew = rel(d, willett_rupture(rh, v, 0.0));
            eprintln!("R2/R1={r2} V={v}: D_rupt={d:.6} Lian {el:.4} Willett15 {ew:.4}");
            // Oracle: Lian within 0.1–5.1 %, Willett eq. 15 within 0.05–0.5 % (θ = 0, equal
            // spheres; with the harmonic radius it drifts to ~6 % at V = 0.1, R2 = 2R1).
            assert!(el < 0.06, "Lian: {el}");
            if r1 == r2 {
                assert!(ew < 0.01, "Willett eq. 15: {ew}");
            }
            wl = wl.max(el);
            ww = ww.max(ew);
        }
    }
    // θ = 20°: Lian's (1 + θ/2) factor, oracle 0.9–3.4 % from it.
    for &v in &[1e-3, 1e-2] {
        let d = rupture_volume(&pair(1.0, 1.0, 0.0, 20.0), v).unwrap();
        let el = rel(d, lian_rupture(v, 20f64.to_radians()));
        eprintln!("θ=20 V={v}: Lian {el:.4}");
        assert!(el < 0.05, "Lian θ=20°: {el}");
    }
    eprintln!("worst Lian {wl:.4}, Willett eq. 15 {ww:.4}");
}

/// Eq. 7.4 as the first integral: the force is the same at both contact lines and the neck.
#[test]
fn force_first_integral_is_constant_along_the_meridian() {
    let mut worst: f64 = 0.0;
    for &r2 in &[1.0, 2.33, 0.5] {
        for &th in &[0.0, 0.35] {
            for &u in &[-0.5, 1.0, 16.0] {
                for &d1 in &[0.05, 0.2, 0.5] {
                    let Some(m) = shoot(r2, th, u, d1) else {
                        continue;
                    };
                    let f2 = force_at_contact2(r2, th, u, &m);
                    worst = worst.max(rel(f2, m.force));
                    if let Some(y) = m.neck {
                        let fneck = 2.0 * PI * y + PI * y * y * u;
                        worst = worst.max(rel(fneck, m.force));
                    }
                }
            }
        }
    }
    eprintln!("worst first-integral mismatch {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn overlap_is_treated_as_contact() {
    let a = solve_pc(&pair(1.0, 2.0, -0.01, 0.0), 8.0).unwrap();
    let b = solve_pc(&pair(1.0, 2.0, 0.0, 0.0), 8.0).unwrap();
    assert_eq!(a.force, b.force);
    let a = solve_volume(&pair(1.0, 2.0, -0.01, 0.0), 1e-3).unwrap();
    let b = solve_volume(&pair(1.0, 2.0, 0.0, 0.0), 1e-3).unwrap();
    assert_eq!(a.force, b.force);
    // Contact is the force maximum (thesis Fig. 7.3).
    let c = solve_volume(&pair(1.0, 2.0, 0.01, 0.0), 1e-3).unwrap();
    assert!(c.force < b.force);
}

/// A contact bridge formed at pc·R/γ = 16 has V ≈ 0.010 R³; at that pc it breaks at
/// D = 0.066 R, at that volume at D = 0.219 R, with pc < 0 before (research note §1).
#[test]
fn constant_volume_bridge_outlasts_the_fixed_pressure_one() {
    let p = pair(1.0, 1.0, 0.0, 0.0);
    let b = solve_pc(&p, 16.0).unwrap();
    assert!((b.volume - 0.010).abs() < 0.001, "V = {}", b.volume);
    let d_pc = b.rupture_distance;
    let d_v = rupture_volume(&p, b.volume).unwrap();
    assert!(
        (d_pc - 0.0656).abs() < 1e-3 && (d_v - 0.219).abs() < 2e-3,
        "{d_pc} {d_v}"
    );
    let near = solve_volume(&pair(1.0, 1.0, 0.999 * d_v, 0.0), b.volume).unwrap();
    assert!(near.pc < 0.0, "pc near constant-volume rupture {}", near.pc);
    // Beyond both: no bridge.
    assert!(solve_volume(&pair(1.0, 1.0, 1.001 * d_v, 0.0), b.volume).is_err());
    assert!(solve_pc(&pair(1.0, 1.0, 1.001 * d_pc, 0.0), 16.0).is_err());
}
