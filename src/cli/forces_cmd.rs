//! `porestudy forces PACKING --pc-norm X`: fluid forces on every sphere and wall at one step of
//! a drainage (thesis §3.3), as CSV; optionally a VTK file of pores, spheres and force vectors.
use super::sim_cmd::NetArgs;
use anyhow::{Context, Result};
use clap::Args;
use porestudy::drainage::{self, Cascade, DrainageSpec, Schedule, Side, Trapping};
use porestudy::geometry::WALLS;
use porestudy::mechanics::{self, FluidArea, ForceOptions, ForceVectors};
use porestudy::network::{self, NetworkOptions};
use porestudy::packing::io;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

#[derive(Args)]
pub struct ForcesArgs {
    #[command(flatten)]
    pub net: NetArgs,
    /// Imposed p̄c = pc·D̄/γ (D̄ number-mean diameter; thesis eq. 4.1); must be a schedule value.
    #[arg(long)]
    pub pc_norm: f64,
    #[arg(long, value_enum, default_value_t = Trapping::With)]
    pub trapping: Trapping,
    #[arg(long, value_enum, default_value_t = Side::Open)]
    pub side: Side,
    #[arg(long, value_enum, default_value_t = Cascade::PerStep)]
    pub cascade: Cascade,
    /// Largest p̄c of the drainage schedule.
    #[arg(long, default_value_t = 25.0)]
    pub pc_max: f64,
    /// Number of schedule steps (steps + 1 values p̄c_k = max(k·max/steps, 1e-5)).
    #[arg(long, default_value_t = 200)]
    pub steps: usize,
    /// NW-phase pressure p_n (Pa); the W reservoir has p_n − pc.
    #[arg(long, default_value_t = 0.0)]
    pub p_n: f64,
    /// Fluid area of the interfacial term: `network` = a − Σ sectors (a W/NW facet transmits
    /// Δp·a exactly); `yade` = YADE's |a − Σ sectors + S0|.
    #[arg(long, value_enum, default_value_t = FluidArea::Network)]
    pub fluid_area: FluidArea,
    /// Output CSV (default: stdout).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also write a legacy-VTK file: pores as tetrahedra, spheres, force vectors.
    #[arg(long)]
    pub vtk: Option<PathBuf>,
}

fn net_options(a: &NetArgs) -> NetworkOptions {
    NetworkOptions {
        wall_throat: a.wall_throat,
        walls: a.walls,
        gamma: a.gamma,
        ..Default::default()
    }
}

pub fn forces_cmd(a: &ForcesArgs) -> Result<()> {
    anyhow::ensure!(
        a.net.gamma.is_finite() && a.net.gamma > 0.0,
        "--gamma {} must be a positive surface tension (N/m)",
        a.net.gamma
    );
    anyhow::ensure!(
        a.pc_norm.is_finite() && a.pc_norm >= 0.0,
        "--pc-norm {} must be a finite non-negative p̄c",
        a.pc_norm
    );
    anyhow::ensure!(a.p_n.is_finite(), "--p-n {} must be finite", a.p_n);
    let p = io::read(&a.net.packing)?;
    let (net, _hygiene) = network::build_checked(&p, &net_options(&a.net))
        .with_context(|| format!("building the network of {}", a.net.packing.display()))?;
    let spec = DrainageSpec {
        trapping: a.trapping,
        cascade: a.cascade,
        side: a.side,
        schedule: Schedule::Normalised {
            max: a.pc_max,
            steps: a.steps,
        },
        gamma: a.net.gamma,
        d_mean: p.mean_diameter(),
        pore_body_pressure: None,
    };
    let ev = drainage::solve(&net, &spec)?;
    let sched = &ev.schedule.pc_norm;
    let step = (0..sched.len())
        .min_by(|&i, &j| {
            (sched[i] - a.pc_norm)
                .abs()
                .total_cmp(&(sched[j] - a.pc_norm).abs())
        })
        .context("empty schedule")?;
    anyhow::ensure!(
        (sched[step] - a.pc_norm).abs() <= 1e-9 * a.pc_norm.max(1.0),
        "--pc-norm {} is not a value of the schedule (--pc-max {} --steps {}); nearest: {}",
        a.pc_norm,
        a.pc_max,
        a.steps,
        sched[step]
    );
    let opts = ForceOptions {
        fluid_area: a.fluid_area,
        ..Default::default()
    };
    let fv = ForceVectors::new(&net, &p.centers, &p.radii, opts)?;
    let pr = mechanics::pore_pressures(&net, &ev, step, a.p_n)?;
    let f = fv.evaluate(&pr)?;
    let b = &net.bbox;
    let mid = [0, 1, 2].map(|i| 0.5 * (b.min[i] + b.max[i]));
    let mut out = String::from("id,kind,x,y,z,r,fx,fy,fz,fcx,fcy,fcz,ftx,fty,ftz\n");
    for v in 0..f.n_bodies() {
        let (kind, pos, r) = if v < WALLS as usize {
            let mut c = mid;
            c[v / 2] = if v.is_multiple_of(2) {
                b.min[v / 2]
            } else {
                b.max[v / 2]
            };
            ("wall", c, 0.0)
        } else {
            let k = v - WALLS as usize;
            ("sphere", p.centers[k], p.radii[k])
        };
        let (t, c, i) = (f.total(v), f.pressure[v], f.interfacial[v]);
        writeln!(
            out,
            "{v},{kind},{},{},{},{r},{},{},{},{},{},{},{},{},{}",
            pos[0], pos[1], pos[2], t[0], t[1], t[2], c[0], c[1], c[2], i[0], i[1], i[2]
        )?;
    }
    match &a.output {
        Some(o) => {
            porestudy::store::write_atomic(o, out.as_bytes())?;
            eprintln!(
                "forces at p̄c = {} (step {step}, pc = {} Pa) written to {}",
                sched[step],
                ev.schedule.pc[step],
                o.display()
            );
        }
        None => std::io::stdout().write_all(out.as_bytes())?,
    }
    if let Some(path) = &a.vtk {
        let mut buf = Vec::new();
        mechanics::vtk::write_phase_vtk(
            &mut buf,
            &net,
            &p.centers,
            &p.radii,
            &ev,
            step,
            a.p_n,
            Some(&f),
        )?;
        porestudy::store::write_atomic(path, &buf)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
