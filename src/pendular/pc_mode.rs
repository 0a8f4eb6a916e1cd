//! Imposed-pressure bridges (thesis eq. 7.5): at fixed u = pc·R1/γ the family of meridians is
//! parametrised by δ1; D(δ1) rises to one maximum D_rupt(u) and falls. The fixed-pc-stable
//! branch is the large-δ1 side (Duriez's `solveLaplace_uc`, research/pendular.md §1), which has
//! exactly one bridge for every D ≤ D_rupt(u). Dimensionless units of [`super::shoot`].

use super::roots::{golden_max, illinois};
use super::shoot::{shoot, Meridian};

/// Relative slack on the rupture test: the computed D_rupt is accurate to ~1e-10, so a gap
/// within this fraction above it is the rupture bridge itself, not "no bridge".
pub const RUPTURE_SLACK: f64 = 1e-9;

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
        45,
    )?;
    Some(m)
}

/// A large-δ1 bound of the stable branch: the first scan angle above the maximum where
/// D < `below` (δ1, D).
pub fn upper_bracket(
    r2: f64,
    theta: f64,
    u: f64,
    rupt: &Meridian,
    below: f64,
) -> Option<(f64, f64)> {
    for i in 0..SCAN_N {
        let d = scan_angle(i);
        if d <= rupt.delta1 {
            continue;
        }
        match shoot(r2, theta, u, d) {
            Some(m) if m.gap < below => return Some((d, m.gap)),
            Some(_) => {}
            None => return None,
        }
    }
    None
}

/// The stable-branch bridge at `gap` between the bracket `lo` (δ1, D > gap) and `hi`
/// (δ1, D < gap) on the large-δ1 side of the maximum.
pub fn solve_between(
    r2: f64,
    theta: f64,
    u: f64,
    gap: f64,
    lo: (f64, f64),
    hi: (f64, f64),
) -> Option<Meridian> {
    let (_, m) = illinois(
        |d| shoot(r2, theta, u, d).map(|m| (m.gap - gap, m)),
        lo.0,
        lo.1 - gap,
        hi.0,
        hi.1 - gap,
        1e-15,
    )?;
    Some(m)
}

/// The stable-branch bridge at gap `gap` ≥ 0 given the rupture bridge of the family.
pub fn solve_with(r2: f64, theta: f64, u: f64, gap: f64, rupt: &Meridian) -> Option<Meridian> {
    if gap > rupt.gap * (1.0 + RUPTURE_SLACK) {
        return None;
    }
    if gap >= rupt.gap {
        return Some(*rupt);
    }
    let hi = upper_bracket(r2, theta, u, rupt, gap)?;
    solve_between(r2, theta, u, gap, (rupt.delta1, rupt.gap), hi)
}

/// Imposed-pressure bridge at gap `gap` ≥ 0: `(bridge, rupture bridge)`.
pub fn solve(r2: f64, theta: f64, u: f64, gap: f64) -> Option<(Meridian, Meridian)> {
    let rupt = rupture(r2, theta, u)?;
    solve_with(r2, theta, u, gap, &rupt).map(|m| (m, rupt))
}
