//! Throat (facet) geometry: facet area, sphere sectors, solid contour lengths, entry radius.
//!
//! Facet shapes (yade-2pfv.md §1.4, thesis fig. 3.9), in the plane limit of the wall spheres:
//! * 0 walls: the centre triangle; sector ½r²θ and arc rθ at each vertex.
//! * 1 wall (spheres P, Q): the trapezoid between PQ and its projection on the wall,
//!   area ½(h_P + h_Q)·d, d = |P′Q′|; θ_P = angle(PQ, −n); the wall's contour length is d.
//! * 2 walls (sphere S): the rectangle between S and the wall edge, area h₁h₂; θ = π/2, arc
//!   πr/2; wall 1 gets contour h₂ (distance to wall 2) and wall 2 gets h₁.
//!
//! Void area = area − Σ sectors (YADE HEAD; appendix eq. 7.14 without the menisci).

use super::msp::{self, MspSolver};
use super::vec3::{angle, cross, norm, sub};
use super::walls::{Vertex, Walls};
use super::WallThroat;
use std::f64::consts::{FRAC_PI_2, PI};

/// Geometry of one throat, per vertex in the throat's vertex order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThroatGeom {
    pub area: f64,
    pub sector: [f64; 3],
    pub solid_length: [f64; 3],
    pub entry_radius: f64,
    /// Upper bound of the entry radius: the inscribed circle (MS-P r_max).
    pub inscribed_radius: f64,
}

/// Throat geometry for facet vertices `v`.
pub fn throat_geometry(
    v: &[Vertex; 3],
    walls: &Walls,
    mode: WallThroat,
    solver: MspSolver,
) -> ThroatGeom {
    let mut wall_pos = [0usize; 3];
    let mut sphere_pos = [0usize; 3];
    let (mut nw, mut ns) = (0, 0);
    for (i, x) in v.iter().enumerate() {
        match x {
            Vertex::Wall(_) => {
                wall_pos[nw] = i;
                nw += 1;
            }
            Vertex::Sphere(..) => {
                sphere_pos[ns] = i;
                ns += 1;
            }
        }
    }
    let sph = |i: usize| match v[i] {
        Vertex::Sphere(c, r) => (c, r),
        Vertex::Wall(_) => ([f64::NAN; 3], f64::NAN),
    };
    let wall = |i: usize| match v[i] {
        Vertex::Wall(k) => k,
        Vertex::Sphere(..) => usize::MAX,
    };
    let mut g = ThroatGeom {
        area: 0.0,
        sector: [0.0; 3],
        solid_length: [0.0; 3],
        entry_radius: 0.0,
        inscribed_radius: 0.0,
    };
    match nw {
        0 => {
            let (pa, ra) = sph(0);
            let (pb, rb) = sph(1);
            let (pc, rc) = sph(2);
            g.area = 0.5 * norm(cross(sub(pa, pc), sub(pb, pc)));
            let t = msp::SphereThroat::new(pa, ra, pb, rb, pc, rc);
            // interior angles (appendix eqs. 7.10–7.12)
            let th = t.theta();
            let r = [ra, rb, rc];
            for i in 0..3 {
                g.sector[i] = 0.5 * r[i] * r[i] * th[i];
                g.solid_length[i] = r[i] * th[i];
            }
            let r_max = msp::inscribed_radius(pa, ra, pb, rb, pc, rc);
            if r_max.is_finite() {
                g.inscribed_radius = r_max;
                g.entry_radius = t.entry_radius(r_max, solver);
            }
        }
        1 => {
            let k = wall(wall_pos[0]);
            let (ip, iq) = (sphere_pos[0], sphere_pos[1]);
            let ((p, rp), (q, rq)) = (sph(ip), sph(iq));
            let (hp, hq) = (walls.height(k, p), walls.height(k, q));
            let d = norm(sub(walls.project(k, q), walls.project(k, p)));
            let e = norm(sub(q, p));
            g.area = 0.5 * (hp + hq) * d;
            // cos θ_P = (h_P − h_Q)/e, sin θ_P = d/e (e² = d² + (h_P − h_Q)²)
            let (tp, tq) = if e > 0.0 {
                (angle(d, hp - hq), angle(d, hq - hp))
            } else {
                (FRAC_PI_2, FRAC_PI_2)
            };
            g.sector[ip] = 0.5 * rp * rp * tp;
            g.sector[iq] = 0.5 * rq * rq * tq;
            g.solid_length[ip] = rp * tp;
            g.solid_length[iq] = rq * tq;
            g.solid_length[wall_pos[0]] = d;
            g.inscribed_radius = msp::inscribed_radius_wall1(hp, rp, hq, rq, d);
            g.entry_radius = msp::wall1_radius(hp, rp, hq, rq, d, mode, solver);
        }
        2 => {
            let (k1, k2) = (wall(wall_pos[0]), wall(wall_pos[1]));
            let is = sphere_pos[0];
            let (s, rs) = sph(is);
            if Walls::axis(k1) != Walls::axis(k2) {
                let (h1, h2) = (walls.height(k1, s), walls.height(k2, s));
                g.area = h1 * h2;
                g.sector[is] = 0.25 * PI * rs * rs;
                g.solid_length[is] = FRAC_PI_2 * rs;
                g.solid_length[wall_pos[0]] = h2.abs();
                g.solid_length[wall_pos[1]] = h1.abs();
                g.inscribed_radius = msp::inscribed_radius_wall2(h1, h2, rs);
                g.entry_radius = msp::wall2_radius(h1, h2, rs, mode, solver);
            }
        }
        _ => {}
    }
    g
}
