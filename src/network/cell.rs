//! Pore (cell) geometry: total volume, solid sectors, void volume, power centre, barycentre.
//!
//! Total volume (yade-2pfv.md §1.3, thesis fig. 3.8):
//! * 0 walls: the tetrahedron.
//! * 1 wall: the truncated prism between the sphere-centre triangle and its projection on the
//!   wall = projected area × mean height.
//! * 2 walls (perpendicular): the region between the segment AB and the wall edge, whose
//!   cross-section at abscissa t along the edge is the rectangle h₀(t)·h₁(t):
//!   V = |Δt|·(h₀ᴬh₁ᴬ/3 + h₀ᴮh₁ᴮ/3 + (h₀ᴬh₁ᴮ + h₀ᴮh₁ᴬ)/6). This equals YADE's two-triangle
//!   sum Vol1 + Vol2 (exact for the planar quadrilateral A, B, B_S, A_S swept to wall 1).
//! * 3 walls: the box between the centre and the corner.
//!
//! Solid part: Σ over the sphere vertices of r³Ω/3, Ω the solid angle of the cell at the centre
//! (Van Oosterom–Strackee), where a wall vertex contributes the direction toward its plane —
//! the exact limit of YADE's far wall-sphere centre.

use super::vec3::{add, angle, cross, det3, dot, norm, scale, sub, V3};
use super::walls::{Vertex, Walls};

/// Geometry of one pore.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoreGeom {
    pub total: f64,
    pub solid: f64,
    pub center: V3,
    pub barycenter: V3,
    pub walls: u8,
}

/// Solid angle subtended at the origin by the trihedron of edge vectors a, b, c
/// (Van Oosterom & Strackee 1983): tan(Ω/2) = |det| / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|).
/// The atan2 form (here [`angle`], portable) is valid for Ω > π as well (YADE's |2 atan(·)|
/// is not).
pub fn solid_angle(a: V3, b: V3, c: V3) -> f64 {
    let (la, lb, lc) = (norm(a), norm(b), norm(c));
    let num = det3(a, b, c).abs();
    let den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    2.0 * angle(num, den)
}

/// Pore geometry of a cell with vertices `v` (walls resolved to planes).
pub fn pore_geometry(v: &[Vertex; 4], walls: &Walls) -> PoreGeom {
    let mut mask = 0u8;
    let mut spheres: [(V3, f64); 4] = [([0.0; 3], 0.0); 4];
    let mut ns = 0;
    let mut wk: [usize; 4] = [0; 4];
    let mut nw = 0;
    for x in v {
        match *x {
            Vertex::Wall(k) => {
                mask |= 1 << k;
                wk[nw] = k;
                nw += 1;
            }
            Vertex::Sphere(c, r) => {
                spheres[ns] = (c, r);
                ns += 1;
            }
        }
    }
    let wk = &wk[..nw];
    let sp = &spheres[..ns];
    let total = total_volume(sp, wk, walls);
    // Solid sectors: Ω at each sphere vertex from its three edge directions.
    let mut solid = 0.0;
    for (i, x) in v.iter().enumerate() {
        if let Vertex::Sphere(c, r) = *x {
            let mut dirs = [[0.0; 3]; 3];
            let mut m = 0;
            for (j, y) in v.iter().enumerate() {
                if j == i {
                    continue;
                }
                dirs[m] = match *y {
                    Vertex::Sphere(cj, _) => sub(cj, c),
                    Vertex::Wall(k) => Walls::toward(k),
                };
                m += 1;
            }
            let omega = solid_angle(dirs[0], dirs[1], dirs[2]);
            solid += r * r * r * omega / 3.0;
        }
    }
    let barycenter = if ns > 0 {
        let mut s = [0.0; 3];
        for (c, _) in sp {
            s = add(s, *c);
        }
        scale(s, 1.0 / ns as f64)
    } else {
        [f64::NAN; 3]
    };
    let center = power_center(sp, wk, walls).unwrap_or_else(|| {
        // Degenerate (flat) cell: the barycentre, moved onto the wall planes.
        let mut p = barycenter;
        for &k in wk {
            p = walls.project(k, p);
        }
        p
    });
    PoreGeom {
        total,
        solid,
        center,
        barycenter,
        walls: mask,
    }
}

fn distinct_axes(wk: &[usize]) -> bool {
    let mut seen = [false; 3];
    for &k in wk {
        let a = Walls::axis(k);
        if seen[a] {
            return false;
        }
        seen[a] = true;
    }
    true
}

/// Total volume with the plane formulas (module doc). Cells with two walls on the same axis
/// (a sample one sphere thick) have no prism decomposition; their volume is 0.
pub fn total_volume(sp: &[(V3, f64)], wk: &[usize], walls: &Walls) -> f64 {
    if !distinct_axes(wk) {
        return 0.0;
    }
    match wk.len() {
        0 => {
            let p0 = sp[0].0;
            (det3(sub(sp[1].0, p0), sub(sp[2].0, p0), sub(sp[3].0, p0)) / 6.0).abs()
        }
        1 => {
            let k = wk[0];
            let a = Walls::axis(k);
            let n = cross(sub(sp[0].0, sp[1].0), sub(sp[0].0, sp[2].0));
            let hmean =
                (walls.height(k, sp[0].0) + walls.height(k, sp[1].0) + walls.height(k, sp[2].0))
                    / 3.0;
            (0.5 * n[a] * hmean).abs()
        }
        2 => {
            let (k0, k1) = (wk[0], wk[1]);
            let t = 3 - Walls::axis(k0) - Walls::axis(k1);
            let (a, b) = (sp[0].0, sp[1].0);
            let (ua, va) = (walls.height(k0, a), walls.height(k1, a));
            let (ub, vb) = (walls.height(k0, b), walls.height(k1, b));
            ((b[t] - a[t]) * (ua * va / 3.0 + ub * vb / 3.0 + (ua * vb + ub * va) / 6.0)).abs()
        }
        3 => {
            let a = sp[0].0;
            (walls.height(wk[0], a) * walls.height(wk[1], a) * walls.height(wk[2], a)).abs()
        }
        _ => 0.0,
    }
}

/// Power centre (weighted circumcentre, weights r²) of the spheres, constrained to the wall
/// planes of the wall vertices (the R → ∞ limit, yade-2pfv.md §1.1). None if singular.
pub fn power_center(sp: &[(V3, f64)], wk: &[usize], walls: &Walls) -> Option<V3> {
    if !distinct_axes(wk) || sp.is_empty() {
        return None;
    }
    let (p0, r0) = sp[0];
    // Unknown y = x − p0. Equal power with sphere i: 2 d_i·y = |d_i|² − r_i² + r0².
    let mut fixed = [None::<f64>; 3];
    for &k in wk {
        let a = Walls::axis(k);
        fixed[a] = Some(walls.coord[k] - p0[a]);
    }
    // Free axes (no heap allocation: this runs once per pore).
    let mut free_buf = [0usize; 3];
    let mut n_free = 0;
    for (a, f) in fixed.iter().enumerate() {
        if f.is_none() {
            free_buf[n_free] = a;
            n_free += 1;
        }
    }
    let free = &free_buf[..n_free];
    let mut rows = [[0.0; 3]; 3];
    let mut rhs = [0.0; 3];
    for (i, &(pi, ri)) in sp.iter().enumerate().skip(1) {
        let d = sub(pi, p0);
        let mut b = dot(d, d) - ri * ri + r0 * r0;
        for a in 0..3 {
            if let Some(y) = fixed[a] {
                b -= 2.0 * d[a] * y;
            }
        }
        for (col, &a) in free.iter().enumerate() {
            rows[i - 1][col] = 2.0 * d[a];
        }
        rhs[i - 1] = b;
    }
    let n = free.len();
    if n != sp.len() - 1 {
        return None;
    }
    let sol: [f64; 3] = match n {
        0 => [0.0; 3],
        1 => {
            if rows[0][0] == 0.0 {
                return None;
            }
            [rhs[0] / rows[0][0], 0.0, 0.0]
        }
        2 => {
            let det = rows[0][0] * rows[1][1] - rows[0][1] * rows[1][0];
            if det == 0.0 || !det.is_finite() {
                return None;
            }
            [
                (rhs[0] * rows[1][1] - rows[0][1] * rhs[1]) / det,
                (rows[0][0] * rhs[1] - rhs[0] * rows[1][0]) / det,
                0.0,
            ]
        }
        3 => {
            let det = det3(rows[0], rows[1], rows[2]);
            if det == 0.0 || !det.is_finite() {
                return None;
            }
            // Cramer's rule, columns replaced by rhs.
            let col = |j: usize| [rows[0][j], rows[1][j], rows[2][j]];
            let (c0, c1, c2) = (col(0), col(1), col(2));
            [
                det3(rhs, c1, c2) / det,
                det3(c0, rhs, c2) / det,
                det3(c0, c1, rhs) / det,
            ]
        }
        _ => return None,
    };
    let mut x = p0;
    for a in 0..3 {
        x[a] = match fixed[a] {
            Some(y) => p0[a] + y,
            None => 0.0,
        };
    }
    for (col, &a) in free.iter().enumerate() {
        x[a] = p0[a] + sol[col];
    }
    for &k in wk {
        x[Walls::axis(k)] = walls.coord[k];
    }
    if x.iter().all(|c| c.is_finite()) {
        Some(x)
    } else {
        None
    }
}
