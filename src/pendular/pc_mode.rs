//! Imposed-pressure bridges (thesis eq. 7.5): at fixed u = pc·R1/γ the family of meridians is
//! parametrised by δ1; D(δ1) rises to one maximum D_rupt(u) and falls. The fixed-pc-stable
//! branch is the large-δ1 side (Duriez's `solveLaplace_uc`, research/pendular.md §1), which has
//! exactly one bridge for every D ≤ D_rupt(u). Dimensionless units of [`super::shoot`].

use super::roots::{golden_max, illinois};
use super::shoot::{shoot, Meridian};

/// Filling-angle scan for the family (log-spaced, degrees): wide enough for u up to ~10⁴
/// (maximum near 0.2°) and down to convex bridges.
const SCAN_LO_DEG: f64 = 0.01;
const SCAN_HI_DEG: f64 = 89.0;
const SCAN_N: usize = 72;

fn scan_angle(i: usize) -> f64 {
    let t = i as f64 / (SCAN_N - 1) as f64;
    (SCAN_LO_DEG * (SCAN_HI_DEG / SCAN_LO_DEG).powf(t)).to_radians()
}

/// The maximum of D(δ1) at fixed u: (δ1 at rupture, the rupture bridge). `None` if the family
/// has no bridge at all.
pub fn rupture(r2: f64, theta: f64, u: f64) -> Option<Meridian> {
    let scan: Vec<Option<Meridian>> = (0..SCAN_N)
        .map(|i| shoot(r2, theta, u, scan_angle(i)))
        .collect();
    let best = (0..SCAN_N)
        .filter_map(|i| scan[i].map(|m| (i, m.gap)))
        .fold(None::<(usize, f64)>, |acc, (i, g)| match acc {
            Some((_, bg)) if bg >= g => acc,
            _ => Some((i, g)),
        })?;
    let i = best.0;
    let a = scan_angle(i.saturating_sub(1));
    let b = scan_angle((i + 1).min(SCAN_N - 1));
    let (_, _, m) = golden_max(
        |x| shoot(r2, theta, u, x.exp()).map(|m| (m.gap, m)),
        a.ln(),
        b.ln(),
        60,
    )?;
    Some(m)
}

/// The stable-branch bridge at gap `gap` ≥ 0 given the rupture bridge of the family.
pub fn solve_with(r2: f64, theta: f64, u: f64, gap: f64, rupt: &Meridian) -> Option<Meridian> {
    if gap > rupt.gap {
        return None;
    }
    if gap == rupt.gap {
        return Some(*rupt);
    }
    // Bracket on the large-δ1 side: first scan angle above the maximum with D < gap.
    let lo = rupt.delta1;
    let mut hi = None;
    for i in 0..SCAN_N {
        let d = scan_angle(i);
        if d <= lo {
            continue;
        }
        match shoot(r2, theta, u, d) {
            Some(m) if m.gap < gap => {
                hi = Some((d, m.gap));
                break;
            }
            Some(_) => {}
            None => break,
        }
    }
    let (hi, dhi) = hi?;
    let (_, m) = illinois(
        |d| shoot(r2, theta, u, d).map(|m| (m.gap - gap, m)),
        lo,
        rupt.gap - gap,
        hi,
        dhi - gap,
        1e-15,
    )?;
    Some(m)
}

/// Imposed-pressure bridge at gap `gap` ≥ 0: `(bridge, rupture bridge)`.
pub fn solve(r2: f64, theta: f64, u: f64, gap: f64) -> Option<(Meridian, Meridian)> {
    let rupt = rupture(r2, theta, u)?;
    solve_with(r2, theta, u, gap, &rupt).map(|m| (m, rupt))
}
