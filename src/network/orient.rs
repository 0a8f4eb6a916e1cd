//! Oriented facet (throat) geometry for the fluid forces (thesis §3.3; yade-2pfv.md §1.4, §6):
//! the unit normal of every throat pointing **into its first pore** `throat_pores[t][0]`, the
//! facet area vector in the plane limit of the wall spheres, and YADE's fluid area with the
//! sphere–edge overlap correction S0.
//!
//! **Orientation by the triangulation, not by power centres.** Every cell is positively
//! oriented (`geometry::Triangulation` contract: orient3d(v0, v1, v2, v3) > 0, decided by exact
//! predicates with the walls at their fictitious-sphere positions). For facet j (opposite local
//! vertex j, vertices `FACET_VERTICES[j]` in that order) the vector N = (b − a) × (c − a)
//! therefore points into the cell for j = 1, 3 and out of it for j = 0, 2 ([`FACET_SIGN`]).
//! This is the "side of the opposite vertex" rule, decided exactly instead of by the sign of a
//! rounded dot product. YADE orients by the power centres (S·(c_nb − c_cell) ≤ 0), which can
//! flip the normal of a facet of an obtuse or sliver cell (research note §7.8).
//!
//! The plane limit of N (the wall-sphere centre C = X − R_f·n_w, R_f → ∞, n_w inward):
//! * 0 walls: N = ½(b − a) × (c − a), the triangle.
//! * 1 wall (cyclic order w, P, Q): (P − C) × (Q − C) → R_f·n_w × (Q − P); magnitude the
//!   trapezoid between PQ and its projection, ½(h_P + h_Q)·d (as `network::facet`).
//! * 2 walls (cyclic order w1, w2, S): (C2 − C1) × (S − C1) → R_f²·n1 × n2; magnitude h1·h2
//!   (the full rectangle, as YADE and `network::facet`).
//!
//! Cyclic rotations of (a, b, c) leave N unchanged, so the rotation to the canonical order does
//! not change the sign.

use super::build::FACET_VERTICES;
use super::vec3::{angle, cross, dot, norm, scale, sub, V3};
use super::walls::{vertex, Vertex, Walls};
use super::{PoreNetwork, NO_THROAT};
use rayon::prelude::*;

/// Sign of N = (b − a) × (c − a) of facet j (vertices `FACET_VERTICES[j]`) relative to the
/// inward normal of a positively oriented cell: det(v1 − v0, v2 − v0, v3 − v0) > 0 puts v3 on
/// the positive side of (v0, v1, v2); (0, 2, 3, 1) is an even permutation, (1, 2, 3, 0) and
/// (0, 1, 3, 2) are odd.
pub const FACET_SIGN: [f64; 4] = [-1.0, 1.0, -1.0, 1.0];

/// Facet area vector N (plane limit, module docs) for vertices `v` in the given order.
pub fn area_vector(v: &[Vertex; 3], walls: &Walls) -> V3 {
    let is_wall = |x: &Vertex| matches!(x, Vertex::Wall(_));
    let n_walls = v.iter().filter(|x| is_wall(x)).count();
    let rot = |s: usize| [v[s % 3], v[(s + 1) % 3], v[(s + 2) % 3]];
    match n_walls {
        0 => {
            let p = v.map(|x| match x {
                Vertex::Sphere(c, _) => c,
                Vertex::Wall(_) => [f64::NAN; 3],
            });
            scale(cross(sub(p[1], p[0]), sub(p[2], p[0])), 0.5)
        }
        1 => {
            let s = (0..3).find(|&i| is_wall(&v[i])).unwrap_or(0);
            match rot(s) {
                [Vertex::Wall(k), Vertex::Sphere(p, _), Vertex::Sphere(q, _)] => {
                    let h = 0.5 * (walls.height(k, p) + walls.height(k, q));
                    scale(cross(inward(k), sub(q, p)), h)
                }
                _ => [0.0; 3],
            }
        }
        2 => {
            let s = (0..3).find(|&i| !is_wall(&v[i])).unwrap_or(0);
            // canonical (w1, w2, S): start after the sphere
            match rot(s + 1) {
                [Vertex::Wall(k1), Vertex::Wall(k2), Vertex::Sphere(p, _)]
                    if Walls::axis(k1) != Walls::axis(k2) =>
                {
                    let a = walls.height(k1, p) * walls.height(k2, p);
                    scale(cross(inward(k1), inward(k2)), a)
                }
                _ => [0.0; 3],
            }
        }
        _ => [0.0; 3],
    }
}

/// Inward unit normal n_k of wall k (FlowEngine `normal[]`).
#[inline]
pub fn inward(k: usize) -> V3 {
    let mut n = [0.0; 3];
    n[Walls::axis(k)] = Walls::sign(k);
    n
}

/// S0 of YADE `Network::checkSphereFacetOverlap` for the first vertex (in the given order)
/// whose sphere crosses the opposite edge: the circular segment of that sphere beyond the edge,
/// ½(t·r² − 2√(r² − m)·√m), t = 2·acos(√(m/r²)), m the squared distance of the centre to the
/// edge line, tested only when the centre projects inside the edge (yade-2pfv.md §1.4).
/// Plane limit: a wall vertex never crosses an edge between points inside the box; for a
/// sphere P against the edge (Q, wall w) the edge is the perpendicular from Q toward the wall,
/// P projects inside it iff h_P ≤ h_Q, and m = d², the lateral distance; against an edge of two
/// walls the distance is of order R_f: no overlap.
pub fn overlap_correction(v: &[Vertex; 3], walls: &Walls) -> f64 {
    for i in 0..3 {
        let (a, b, c) = (v[i], v[(i + 1) % 3], v[(i + 2) % 3]);
        let Vertex::Sphere(p, r) = a else { continue };
        let m = match (b, c) {
            (Vertex::Sphere(q1, _), Vertex::Sphere(q2, _)) => {
                let e = sub(q2, q1);
                let ee = dot(e, e);
                let t = dot(sub(p, q1), e);
                if ee == 0.0 || !(0.0..=ee).contains(&t) {
                    continue;
                }
                let x = cross(sub(p, q1), e);
                dot(x, x) / ee
            }
            (Vertex::Sphere(q, _), Vertex::Wall(k)) | (Vertex::Wall(k), Vertex::Sphere(q, _)) => {
                if walls.height(k, p) > walls.height(k, q) {
                    continue;
                }
                let d = sub(walls.project(k, q), walls.project(k, p));
                dot(d, d)
            }
            _ => continue,
        };
        let r2 = r * r;
        if m < r2 {
            // t = 2 acos(√(m/r²)) = 2 atan2(√(r² − m), √m) (portable atan)
            let (s, c) = ((r2 - m).sqrt(), m.sqrt());
            let t = 2.0 * angle(s, c);
            return 0.5 * (t * r2 - 2.0 * s * c);
        }
    }
    0.0
}

/// Per throat: the unit normal into `throat_pores[t][0]` (zero for a degenerate facet of zero
/// area) and YADE's fluid area |a − Σσ + S0| (yade-2pfv.md §1.4).
#[derive(Debug, Clone, Default)]
pub struct ThroatNormals {
    pub normal: Vec<V3>,
    pub yade_fluid_area: Vec<f64>,
}

/// Oriented normals and YADE fluid areas of every throat (parallel, element-wise).
pub fn throat_normals(net: &PoreNetwork, centers: &[[f64; 3]], radii: &[f64]) -> ThroatNormals {
    let walls = Walls::new(&net.bbox);
    let nt = net.n_throats();
    let mut out = ThroatNormals {
        normal: vec![[0.0; 3]; nt],
        yade_fluid_area: vec![0.0; nt],
    };
    out.normal
        .par_iter_mut()
        .zip(out.yade_fluid_area.par_iter_mut())
        .enumerate()
        .for_each(|(t, (n, af))| {
            let tv = net.throat_vertices[t];
            let v = tv.map(|x| vertex(x, centers, radii));
            let a = net.throat_pores[t][0] as usize;
            // facet index of t in its first pore (the throat's vertex order is that pore's
            // FACET_VERTICES order, network::build)
            let j = net.pore_throats[a]
                .iter()
                .position(|&x| x as usize == t)
                .unwrap_or(0);
            debug_assert_eq!(FACET_VERTICES[j].map(|i| net.pore_vertices[a][i]), tv);
            let s = area_vector(&v, &walls);
            let len = norm(s);
            *n = if len > 0.0 && len.is_finite() {
                scale(s, FACET_SIGN[j] / len)
            } else {
                [0.0; 3]
            };
            let sig = net.throat_sector_area[t];
            *af = (net.throat_area[t] - sig[0] - sig[1] - sig[2] + overlap_correction(&v, &walls))
                .abs();
        });
    out
}

/// Whether `t` is a real throat index (not the hull marker).
#[inline]
pub fn is_throat(t: u32) -> bool {
    t != NO_THROAT
}
