//! Invariants of a [`PoreNetwork`] (BENCHMARKS.md design record §4), for tests and `porestudy network --check`.

use super::build::{classify, FACET_VERTICES};
use super::{NetworkError, PoreNetwork, NO_THROAT};

/// Relative tolerance of Σ pore total volume = box volume.
pub const VOLUME_REL_TOL: f64 = 1e-10;
/// Relative slack of r_e ≤ r_inscribed.
pub const RADIUS_REL_TOL: f64 = 1e-12;

/// `Ok` when [`violations`] finds nothing, else [`NetworkError::Invalid`] with the list.
pub fn validate(net: &PoreNetwork) -> Result<(), NetworkError> {
    let v = violations(net);
    if v.is_empty() {
        Ok(())
    } else {
        Err(NetworkError::Invalid(v))
    }
}

/// Every violated invariant, as a readable line (at most 20 per kind, then a count).
pub fn violations(net: &PoreNetwork) -> Vec<String> {
    let mut out = Vec::new();
    let np = net.n_pores();
    let nt = net.n_throats();
    let lens_p = [
        ("pore_total_volume", net.pore_total_volume.len()),
        ("pore_volume", net.pore_volume.len()),
        ("pore_center", net.pore_center.len()),
        ("pore_barycenter", net.pore_barycenter.len()),
        ("pore_walls", net.pore_walls.len()),
        ("pore_class", net.pore_class.len()),
        ("pore_throats", net.pore_throats.len()),
    ];
    let lens_t = [
        ("throat_vertices", net.throat_vertices.len()),
        ("throat_area", net.throat_area.len()),
        ("throat_void_area", net.throat_void_area.len()),
        ("throat_sector_area", net.throat_sector_area.len()),
        ("throat_solid_length", net.throat_solid_length.len()),
        ("throat_entry_radius", net.throat_entry_radius.len()),
        ("throat_entry_pressure", net.throat_entry_pressure.len()),
        ("throat_inscribed_radius", net.throat_inscribed_radius.len()),
        ("throat_walls", net.throat_walls.len()),
    ];
    for (name, l) in lens_p {
        if l != np {
            out.push(format!("{name} has {l} entries for {np} pores"));
        }
    }
    for (name, l) in lens_t {
        if l != nt {
            out.push(format!("{name} has {l} entries for {nt} throats"));
        }
    }
    if !out.is_empty() {
        return out;
    }
    let mut kinds: Vec<(&str, Vec<String>)> = Vec::new();
    let mut push = |kind: &'static str, msg: String| {
        if let Some(k) = kinds.iter_mut().find(|k| k.0 == kind) {
            k.1.push(msg);
        } else {
            kinds.push((kind, vec![msg]));
        }
    };

    // Volumes: finite, total > 0, Σ total = box volume.
    let box_v = net.bbox.volume();
    for p in 0..np {
        let (t, v) = (net.pore_total_volume[p], net.pore_volume[p]);
        if !(t.is_finite() && v.is_finite()) {
            push("nan", format!("pore {p}: non-finite volume ({t}, {v})"));
        } else if t <= 0.0 {
            push("volume", format!("pore {p}: total volume {t} ≤ 0"));
        } else if v > t {
            // the solid sectors are non-negative; the void volume itself may be negative for
            // strongly overlapping spheres (YADE does not clamp it either)
            push(
                "volume",
                format!("pore {p}: void volume {v} > total volume {t}"),
            );
        }
        if !net.pore_center[p]
            .iter()
            .chain(&net.pore_barycenter[p])
            .all(|x| x.is_finite())
        {
            push("nan", format!("pore {p}: non-finite centre"));
        }
        if net.pore_class[p] != classify(net.pore_walls[p]) {
            push(
                "class",
                format!(
                    "pore {p}: class {:?} ≠ wall mask {:#08b}",
                    net.pore_class[p], net.pore_walls[p]
                ),
            );
        }
        let mask = net.pore_vertices[p]
            .iter()
            .filter(|&&v| v < 6)
            .fold(0u8, |m, &v| m | (1 << v));
        if mask != net.pore_walls[p] {
            push(
                "class",
                format!("pore {p}: wall mask {:#08b} ≠ vertices", net.pore_walls[p]),
            );
        }
    }
    let sum = net.total_volume();
    if np > 0 && ((sum - box_v) / box_v).abs() > VOLUME_REL_TOL {
        push(
            "volume_sum",
            format!(
                "Σ pore volume {sum:e} ≠ box volume {box_v:e} (rel {:e})",
                (sum - box_v) / box_v
            ),
        );
    }

    // Throats: finite geometry, 0 ≤ r_e ≤ r_inscribed, p_e = γ / r_e.
    for t in 0..nt {
        let r = net.throat_entry_radius[t];
        let ri = net.throat_inscribed_radius[t];
        let finite = net.throat_area[t].is_finite()
            && net.throat_void_area[t].is_finite()
            && net.throat_sector_area[t]
                .iter()
                .chain(&net.throat_solid_length[t])
                .all(|x| x.is_finite())
            && r.is_finite()
            && ri.is_finite()
            && !net.throat_entry_pressure[t].is_nan();
        if !finite {
            push("nan", format!("throat {t}: non-finite geometry or radius"));
            continue;
        }
        if r < 0.0 || r > ri * (1.0 + RADIUS_REL_TOL) {
            push(
                "radius",
                format!("throat {t}: entry radius {r:e} outside [0, r_inscribed = {ri:e}]"),
            );
        }
        let pe = net.throat_entry_pressure[t];
        let expect = if r > 0.0 {
            net.gamma / r
        } else {
            f64::INFINITY
        };
        if pe != expect {
            push("pressure", format!("throat {t}: p_e {pe} ≠ γ/r_e {expect}"));
        }
    }

    // Cross references: throat t joins pores a, b through their facets with the same vertices.
    for t in 0..nt {
        let mut fv = net.throat_vertices[t];
        fv.sort_unstable();
        for &p in &net.throat_pores[t] {
            let p = p as usize;
            if p >= np {
                push("xref", format!("throat {t}: pore {p} out of range"));
                continue;
            }
            match net.pore_throats[p].iter().position(|&x| x as usize == t) {
                None => push("xref", format!("throat {t}: not listed by pore {p}")),
                Some(j) => {
                    let mut g = FACET_VERTICES[j].map(|i| net.pore_vertices[p][i]);
                    g.sort_unstable();
                    if g != fv {
                        push(
                            "xref",
                            format!("throat {t}: vertices differ from facet {j} of pore {p}"),
                        );
                    }
                }
            }
        }
        if net.throat_pores[t][0] == net.throat_pores[t][1] {
            push(
                "xref",
                format!(
                    "throat {t}: joins pore {} to itself",
                    net.throat_pores[t][0]
                ),
            );
        }
    }
    for p in 0..np {
        for &t in &net.pore_throats[p] {
            if t != NO_THROAT
                && (t as usize >= nt || !net.throat_pores[t as usize].contains(&(p as u32)))
            {
                push("xref", format!("pore {p}: throat {t} does not list it"));
            }
        }
    }

    // Edges CSR.
    let ne = net.edge_vertices.len();
    if !(ne == 0 && net.edge_pore_offsets.len() <= 1) {
        if net.edge_pore_offsets.len() != ne + 1
            || net.edge_pore_offsets.windows(2).any(|w| w[0] >= w[1])
            || net.edge_pore_offsets.last().map(|&x| x as usize) != Some(net.edge_pores.len())
        {
            push("edges", "edge CSR offsets inconsistent".to_string());
        } else {
            for e in 0..ne {
                let [a, b] = net.edge_vertices[e];
                for &p in net.edge_pores(e) {
                    let v = net.pore_vertices.get(p as usize);
                    if !v.is_some_and(|v| v.contains(&a) && v.contains(&b)) {
                        push("edges", format!("edge {e}: pore {p} does not contain it"));
                    }
                }
            }
        }
    }

    for (kind, msgs) in kinds {
        let n = msgs.len();
        out.extend(msgs.into_iter().take(20));
        if n > 20 {
            out.push(format!("... {} more '{kind}' violations", n - 20));
        }
    }
    out
}
