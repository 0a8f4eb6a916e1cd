//! The drainage observable tables of a run (thesis ch. 4–5): `curves`, `layers`,
//! `subdomains`, `clusters` and (opt-in) `pores` — each declared once here with the code that
//! builds it from its domain result (`observe::*`, `drainage::Events`).

use super::tables::{Parts, RunData};
use super::RunError;
use crate::drainage;
use crate::network::{PoreClass, PoreNetwork};
use crate::observe::{self, layers::LayerOptions, subdomains::Shape, subdomains::Subdomain};
use crate::store::schema::define_table;
use crate::study::schema::SubdomainShape;
use arrow_array::RecordBatch;

define_table!(
    /// Saturation curve, one row per schedule step.
    curves, "curves", rows = |s| s.steps,
    {
        step: U32,
        pc: F64,
        pc_norm: F64,
        sw: F64,
        sw_with_side: F64OrNull,
        depth_norm: F64,
        n_invaded: U32,
        n_trapped: U32,
    }
);

define_table!(
    /// Layer profiles along y, one row per (step, layer).
    layers, "layers", rows = |s| s.steps * s.layers,
    {
        step: U32,
        pc_norm: F64,
        layer: U32,
        y_lo: F64,
        y_hi: F64,
        y_lo_norm: F64,
        y_hi_norm: F64,
        porosity: F64OrNull,
        sw: F64OrNull,
        n_pores: U32,
    }
);

define_table!(
    /// Subdomain statistics, one row per (step, subdomain).
    subdomains, "subdomains", rows = |s| s.steps * s.subdomains,
    {
        step: U32,
        pc_norm: F64,
        center_id: U32,
        /// Size in D̄.
        size: F64,
        size_m: F64,
        cx: F64,
        cy: F64,
        cz: F64,
        /// Sphere centres inside (N_sub, thesis §5.3).
        n_spheres: U32,
        n_pores: U32,
        porosity: F64OrNull,
        sw: F64OrNull,
    }
);

define_table!(
    /// Trapped W clusters, one row per cluster.
    clusters, "clusters", rows = |s| s.clusters,
    {
        cluster_id: U32,
        n_pores: U32,
        volume: F64,
        volume_fraction: F64,
        trapped_at: F64,
        trapped_at_norm: F64,
        cx: F64,
        cy: F64,
        cz: F64,
    }
);

define_table!(
    /// Per-pore table (opt-in, `[observe] pores = true`).
    pores, "pores", rows = |s| s.pores,
    {
        pore_id: U32,
        x: F64,
        y: F64,
        z: F64,
        volume: F64,
        class: Utf8,
        layer: U32,
        invaded_at: F64OrNull,
        trapped_at: F64OrNull,
    }
);

/// An observable's error, naming it.
fn err(stage: &'static str) -> impl FnOnce(crate::drainage::DrainageError) -> RunError {
    move |source| RunError::Observe { stage, source }
}

/// Producer of `curves`, `layers` (`[observe] layers > 0`), `subdomains` (`[observe]
/// subdomains`), `clusters` and `pores` (`[observe] pores`).
pub(crate) fn observe_parts(d: &RunData) -> Result<Parts, RunError> {
    let obs = &d.study.file.observe;
    let keep = |step: u32| d.keep(step);
    let mut parts = vec![(&curves::TABLE, curves_table(d.rid, d.curve)?)];
    if obs.layers > 0 {
        let t = layers_table(d.rid, d.net, d.events, obs.layers, &d.curve.pc_norm, &keep)?;
        parts.push((&layers::TABLE, t));
    }
    if let Some(sd) = &obs.subdomains {
        let t = subdomains_table(d, sd, &keep)?;
        parts.push((&subdomains::TABLE, t));
    }
    parts.push((
        &clusters::TABLE,
        clusters_table(d.rid, d.net, d.events, d.d_mean, d.run.config.gamma)?,
    ));
    if obs.pores {
        parts.push((
            &pores::TABLE,
            pores_table(d.rid, d.net, d.events, obs.layers)?,
        ));
    }
    Ok(parts)
}

fn curves_table(rid: &str, cv: &observe::curve::Curve) -> Result<RecordBatch, RunError> {
    curves::Columns {
        step: cv.step.clone(),
        pc: cv.pc.clone(),
        pc_norm: cv.pc_norm.clone(),
        sw: cv.sw.clone(),
        sw_with_side: cv.sw_with_side.clone(),
        depth_norm: cv.depth_norm.clone(),
        n_invaded: cv.n_invaded.clone(),
        n_trapped: cv.n_trapped.clone(),
    }
    .batch(rid)
    .map_err(RunError::table(curves::TABLE.name))
}

fn layers_table(
    rid: &str,
    net: &PoreNetwork,
    events: &drainage::Events,
    n_layers: u32,
    pc_norm: &[f64],
    keep: &dyn Fn(u32) -> bool,
) -> Result<RecordBatch, RunError> {
    let box_y = (net.bbox.min[1], net.bbox.max[1] - net.bbox.min[1]);
    let ly = observe::layers::layers(
        net,
        events,
        &LayerOptions {
            n_layers: n_layers as usize,
            include_side: false,
        },
    )
    .map_err(err("layers"))?;
    let idx: Vec<usize> = (0..ly.step.len()).filter(|&i| keep(ly.step[i])).collect();
    let pick = |v: &Vec<f64>| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    layers::Columns {
        step: idx.iter().map(|&i| ly.step[i]).collect(),
        pc_norm: idx.iter().map(|&i| pc_norm[ly.step[i] as usize]).collect(),
        layer: idx.iter().map(|&i| ly.layer[i]).collect(),
        y_lo: pick(&ly.y_lo),
        y_hi: pick(&ly.y_hi),
        y_lo_norm: idx
            .iter()
            .map(|&i| (ly.y_lo[i] - box_y.0) / box_y.1)
            .collect(),
        y_hi_norm: idx
            .iter()
            .map(|&i| (ly.y_hi[i] - box_y.0) / box_y.1)
            .collect(),
        porosity: pick(&ly.porosity),
        sw: pick(&ly.sw),
        n_pores: idx.iter().map(|&i| ly.n_pores[i]).collect(),
    }
    .batch(rid)
    .map_err(RunError::table(layers::TABLE.name))
}

fn subdomains_table(
    d: &RunData,
    sd: &crate::study::schema::SubdomainSpec,
    keep: &dyn Fn(u32) -> bool,
) -> Result<RecordBatch, RunError> {
    let (p, net) = (d.packing, d.net);
    let b = net.bbox;
    let mut doms = Vec::new();
    let mut centre_ids = Vec::new();
    let mut sizes_d = Vec::new();
    let mut cid = 0u32;
    for i in 0..sd.grid[0] {
        for j in 0..sd.grid[1] {
            for k in 0..sd.grid[2] {
                let f = |ax: usize, q: u32, g: u32| {
                    b.min[ax] + (q as f64 + 0.5) / g as f64 * (b.max[ax] - b.min[ax])
                };
                let center = [
                    f(0, i, sd.grid[0]),
                    f(1, j, sd.grid[1]),
                    f(2, k, sd.grid[2]),
                ];
                for sz in &sd.sizes_dmean {
                    let size = sz.0 * d.d_mean;
                    let shape = match sd.shape {
                        SubdomainShape::Cube => Shape::Cube { side: size },
                        SubdomainShape::Sphere => Shape::Sphere { radius: 0.5 * size },
                    };
                    doms.push(Subdomain { center, shape });
                    centre_ids.push(cid);
                    sizes_d.push(sz.0);
                }
                cid += 1;
            }
        }
    }
    let st =
        observe::subdomains::subdomains(net, d.events, &doms, true).map_err(err("subdomains"))?;
    // Spheres whose centre lies inside each subdomain (N_sub of thesis §5.3).
    let n_sph: Vec<u32> = doms
        .iter()
        .map(|d| {
            p.centers
                .iter()
                .filter(|x| match d.shape {
                    Shape::Cube { side } => (0..3).all(|a| (x[a] - d.center[a]).abs() < 0.5 * side),
                    Shape::Sphere { radius } => {
                        (0..3).map(|a| (x[a] - d.center[a]).powi(2)).sum::<f64>() < radius * radius
                    }
                })
                .count() as u32
        })
        .collect();
    let idx: Vec<usize> = (0..st.step.len()).filter(|&i| keep(st.step[i])).collect();
    let dom = |i: usize| st.subdomain[i] as usize;
    let pc_norm = &d.curve.pc_norm;
    subdomains::Columns {
        step: idx.iter().map(|&i| st.step[i]).collect(),
        pc_norm: idx.iter().map(|&i| pc_norm[st.step[i] as usize]).collect(),
        center_id: idx.iter().map(|&i| centre_ids[dom(i)]).collect(),
        size: idx.iter().map(|&i| sizes_d[dom(i)]).collect(),
        size_m: idx.iter().map(|&i| st.size[i]).collect(),
        cx: idx.iter().map(|&i| st.center_x[i]).collect(),
        cy: idx.iter().map(|&i| st.center_y[i]).collect(),
        cz: idx.iter().map(|&i| st.center_z[i]).collect(),
        n_spheres: idx.iter().map(|&i| n_sph[dom(i)]).collect(),
        n_pores: idx.iter().map(|&i| st.n_pores[i]).collect(),
        porosity: idx.iter().map(|&i| st.porosity[i]).collect(),
        sw: idx.iter().map(|&i| st.sw[i]).collect(),
    }
    .batch(d.rid)
    .map_err(RunError::table(subdomains::TABLE.name))
}

fn clusters_table(
    rid: &str,
    net: &PoreNetwork,
    events: &drainage::Events,
    d_mean: f64,
    gamma: f64,
) -> Result<RecordBatch, RunError> {
    let cl = observe::clusters::trapped_clusters(net, events).map_err(err("clusters"))?;
    let counted: f64 = (0..net.n_pores())
        .filter(|&q| matches!(net.pore_class[q], PoreClass::Interior | PoreClass::Side))
        .map(|q| net.pore_volume[q])
        .sum();
    clusters::Columns {
        cluster_id: cl.cluster_id.clone(),
        n_pores: cl.n_pores.clone(),
        volume: cl.volume.clone(),
        volume_fraction: cl
            .volume
            .iter()
            .map(|v| if counted > 0.0 { v / counted } else { 0.0 })
            .collect(),
        trapped_at: cl.trapped_at.clone(),
        // p̄c = pc·D̄/γ (thesis eq. 4.1)
        trapped_at_norm: cl.trapped_at.iter().map(|x| x * d_mean / gamma).collect(),
        cx: cl.centroid_x.clone(),
        cy: cl.centroid_y.clone(),
        cz: cl.centroid_z.clone(),
    }
    .batch(rid)
    .map_err(RunError::table(clusters::TABLE.name))
}

/// Stable text of a pore class in the `pores` table.
pub fn pore_class_name(c: PoreClass) -> &'static str {
    match c {
        PoreClass::Interior => "Interior",
        PoreClass::Side => "Side",
        PoreClass::WReservoir => "WReservoir",
        PoreClass::NwReservoir => "NwReservoir",
    }
}

fn pores_table(
    rid: &str,
    net: &PoreNetwork,
    events: &drainage::Events,
    n_layers: u32,
) -> Result<RecordBatch, RunError> {
    let np = net.n_pores();
    let nl = n_layers.max(1) as f64;
    let box_y = (net.bbox.min[1], net.bbox.max[1] - net.bbox.min[1]);
    pores::Columns {
        pore_id: (0..np as u32).collect(),
        x: net.pore_center.iter().map(|c| c[0]).collect(),
        y: net.pore_center.iter().map(|c| c[1]).collect(),
        z: net.pore_center.iter().map(|c| c[2]).collect(),
        volume: net.pore_volume.clone(),
        class: net
            .pore_class
            .iter()
            .map(|&c| pore_class_name(c).to_string())
            .collect(),
        layer: net
            .pore_center
            .iter()
            .map(|c| {
                (((c[1] - box_y.0) / box_y.1 * nl)
                    .floor()
                    .clamp(0.0, nl - 1.0)) as u32
            })
            .collect(),
        invaded_at: events.invaded_at.clone(),
        trapped_at: events.trapped_at.clone(),
    }
    .batch(rid)
    .map_err(RunError::table(pores::TABLE.name))
}
