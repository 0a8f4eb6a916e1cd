//! `porestudy network PACKING` and `porestudy drain PACKING`: one packing, no study.
use anyhow::{Context, Result};
use clap::Args;
use porestudy::drainage::{self, Cascade, DrainageSpec, Schedule, Side, Trapping};
use porestudy::network::{self, NetworkOptions, NetworkSummary, WallPlacement, WallThroat};
use porestudy::observe;
use porestudy::packing::io;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Clone)]
pub struct NetArgs {
    /// Packing file (YADE-style text or CSV).
    pub packing: PathBuf,
    /// Entry radius of throats touching a wall.
    #[arg(long, value_enum, default_value_t = WallThroat::Inscribed)]
    pub wall_throat: WallThroat,
    /// Wall planes: the file's box or the spheres' bounding box (YADE boundaryUseMaxMin).
    #[arg(long, value_enum, default_value_t = WallPlacement::FileBox)]
    pub walls: WallPlacement,
    /// Surface tension γ (N/m).
    #[arg(long, default_value_t = 0.0728)]
    pub gamma: f64,
}

impl NetArgs {
    fn options(&self) -> NetworkOptions {
        NetworkOptions {
            wall_throat: self.wall_throat,
            walls: self.walls,
            gamma: self.gamma,
            ..Default::default()
        }
    }
}

#[derive(Args)]
pub struct NetworkArgs {
    #[command(flatten)]
    pub net: NetArgs,
    /// Write the per-pore table (CSV).
    #[arg(long)]
    pub pores: Option<PathBuf>,
    /// Write the per-throat table (CSV).
    #[arg(long)]
    pub throats: Option<PathBuf>,
    /// Verify the network invariants (volume sum = box volume, no NaN, cross-references…).
    #[arg(long)]
    pub check: bool,
}

fn build(a: &NetArgs) -> Result<(porestudy::packing::Packing, network::PoreNetwork, f64)> {
    if !(a.gamma.is_finite() && a.gamma > 0.0) {
        return Err(super::UsageError(format!(
            "--gamma {} must be a positive surface tension (N/m)",
            a.gamma
        ))
        .into());
    }
    let p = io::read(&a.packing)?;
    let t = Instant::now();
    let (net, _hygiene) = network::build_checked(&p, &a.options())
        .with_context(|| format!("building the network of {}", a.packing.display()))?;
    Ok((p, net, t.elapsed().as_secs_f64()))
}

fn write_csv(
    path: &std::path::Path,
    f: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>,
) -> Result<()> {
    let mut buf = Vec::new();
    f(&mut buf)?;
    porestudy::store::write_atomic(path, &buf)?;
    println!("wrote {}", path.display());
    Ok(())
}

pub fn network_cmd(a: &NetworkArgs) -> Result<()> {
    for f in [&a.pores, &a.throats].into_iter().flatten() {
        super::check_output_folder(f)?;
    }
    let (_p, net, dt) = build(&a.net)?;
    println!("network of {} built in {dt:.3} s", a.net.packing.display());
    println!("{}", NetworkSummary::new(&net));
    if a.check {
        let v = network::violations(&net);
        if v.is_empty() {
            println!("check: all network invariants hold");
        } else {
            for x in &v {
                eprintln!("violation: {x}");
            }
            anyhow::bail!("{} network invariant violations", v.len());
        }
    }
    if let Some(f) = &a.pores {
        write_csv(f, |b| network::csv::write_pores(&net, b))?;
    }
    if let Some(f) = &a.throats {
        write_csv(f, |b| network::csv::write_throats(&net, b))?;
    }
    Ok(())
}

#[derive(Args)]
pub struct DrainArgs {
    #[command(flatten)]
    pub net: NetArgs,
    #[arg(long, value_enum, default_value_t = Trapping::With)]
    pub trapping: Trapping,
    #[arg(long, value_enum, default_value_t = Side::Open)]
    pub side: Side,
    #[arg(long, value_enum, default_value_t = Cascade::PerStep)]
    pub cascade: Cascade,
    /// Largest p̄c = pc·D̄/γ of the schedule (D̄ number-mean diameter; thesis eq. 4.1).
    #[arg(long, default_value_t = 25.0)]
    pub pc_max: f64,
    /// Number of steps (the schedule has steps + 1 values, p̄c_k = max(k·max/steps, 1e-5)).
    #[arg(long, default_value_t = 200)]
    pub steps: usize,
    /// Curve output (CSV); default: print to stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Write legacy-VTK pore states at these p̄c (next to the output, or in the current folder).
    #[arg(long, num_args = 1..)]
    pub vtk_at: Vec<f64>,
}

pub fn drain_cmd(a: &DrainArgs) -> Result<()> {
    if let Some(f) = &a.output {
        super::check_output_folder(f)?;
    }
    let (p, net, t_net) = build(&a.net)?;
    let d_mean = p.mean_diameter();
    let spec = DrainageSpec {
        trapping: a.trapping,
        cascade: a.cascade,
        side: a.side,
        schedule: Schedule::Normalised {
            max: a.pc_max,
            steps: a.steps,
        },
        gamma: a.net.gamma,
        d_mean,
        pore_body_pressure: None,
    };
    let t = Instant::now();
    let ev = drainage::solve(&net, &spec)?;
    let cv = observe::curve(&net, &ev)?;
    let t_dr = t.elapsed().as_secs_f64();
    let mut out = String::from("step,pc,pc_norm,sw,sw_with_side,depth_norm,n_invaded,n_trapped\n");
    for i in 0..cv.step.len() {
        let sws = if cv.sw_with_side[i].is_finite() {
            format!("{}", cv.sw_with_side[i])
        } else {
            String::new()
        };
        out += &format!(
            "{},{},{},{},{},{},{},{}\n",
            cv.step[i],
            cv.pc[i],
            cv.pc_norm[i],
            cv.sw[i],
            sws,
            cv.depth_norm[i],
            cv.n_invaded[i],
            cv.n_trapped[i]
        );
    }
    match &a.output {
        Some(f) => {
            porestudy::store::write_atomic(f, out.as_bytes())?;
            eprintln!(
                "network {t_net:.3} s, drainage + curve {t_dr:.4} s; wrote {}",
                f.display()
            );
        }
        None => {
            std::io::stdout().write_all(out.as_bytes())?;
        }
    }
    let dir = a
        .output
        .as_ref()
        .and_then(|o| o.parent().map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("."));
    for pcn in &a.vtk_at {
        let mut buf = Vec::new();
        observe::vtk::write_vtk(&mut buf, &net, &ev, pcn * a.net.gamma / d_mean)?;
        let stem = a
            .net
            .packing
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "pores".into());
        let f = dir.join(format!("{stem}_pc{pcn}.vtk"));
        porestudy::store::write_atomic(&f, &buf)?;
        eprintln!("wrote {}", f.display());
    }
    Ok(())
}
