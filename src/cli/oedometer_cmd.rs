//! `porestudy oedometer STATE`: drainage of a consolidated DEM state under oedometer conditions
//! with the fluid forces applied after every step (thesis §4.2, ch. 6): ε11, σ^c, χ^M, χ^m per
//! step as CSV (mechanics::oedometer).
use anyhow::{Context, Result};
use clap::Args;
use porestudy::drainage::{self, Cascade, DrainageSpec, Schedule, Side, Trapping};
use porestudy::mechanics::dem::contact_law::ContactLaw;
use porestudy::mechanics::dem::{io, DemState};
use porestudy::mechanics::oedometer::{self, MechSolver, OedometerOptions};
use porestudy::mechanics::{FluidArea, ForceOptions, WallForces};
use porestudy::network::{self, NetworkOptions, WallPlacement, WallThroat};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct OedometerArgs {
    /// DEM state (porestudy-dem-state format; `porestudy dem import` converts a YADE state).
    pub state: PathBuf,
    #[arg(long, value_enum, default_value_t = Trapping::With)]
    pub trapping: Trapping,
    #[arg(long, value_enum, default_value_t = Side::Open)]
    pub side: Side,
    /// Fluid boundaries: at the spheres' extents (YADE boundaryUseMaxMin, the thesis script's
    /// default) or at the walls.
    #[arg(long, value_enum, default_value_t = WallPlacement::SphereBounds)]
    pub walls: WallPlacement,
    /// Surface tension γ (N/m; the thesis script uses 10 in its metre-sized box).
    #[arg(long, default_value_t = 0.0728)]
    pub gamma: f64,
    /// Schedule: p̄c_k = max(k·max/steps, 1e-5) with D̄ the number-mean diameter (eq. 4.1) …
    #[arg(long, default_value_t = 25.0)]
    pub pc_max: f64,
    #[arg(long, default_value_t = 200)]
    pub steps: usize,
    /// … or the thesis script's 150 steps pg = 1e-5 + 0.1·k, pc = pg·γ/((r_max + r_min)/2).
    #[arg(long)]
    pub script_schedule: bool,
    /// Equilibrium solver of each step (auto: quasi-static unless more than 1 % of the spheres
    /// are loaded chain spheres, then explicit; the run says which).
    #[arg(long, value_enum, default_value_t = MechSolver::Auto)]
    pub solver: MechSolver,
    /// Explicit solver: unbalanced-force tolerance of each step (YADE's 0.01).
    #[arg(long, default_value_t = 0.01)]
    pub unb_tol: f64,
    /// How the walls take the interfacial fluid forces: yade (YADE's facet shares) or normal
    /// (flat frictionless walls take normal forces only; the rest goes to the grains).
    #[arg(long, value_enum, default_value_t = WallForces::Yade)]
    pub wall_forces: WallForces,
    /// Contact law expected of the state (linear | hertz-mindlin): the run uses the law
    /// recorded in the state file, and a state of another law is refused (its contacts'
    /// coefficients are that law's).
    #[arg(long)]
    pub contact_law: Option<ContactLaw>,
    /// Poisson's ratio expected of a hertz-mindlin state's materials (refused if different).
    #[arg(long)]
    pub poisson: Option<f64>,
    /// Output CSV (default: stdout).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Number of layers along y for the local χ (thesis §6.4: 10).
    #[arg(long, default_value_t = 10)]
    pub n_layers: usize,
    /// Per-layer CSV (step × layer: s_w, pc, local pc, Δσ^c_11, χ by eqs. 6.8 and 6.9).
    #[arg(long)]
    pub layers: Option<PathBuf>,
    /// Also write the Parquet tables `mech_curves.parquet` and `mech_layers.parquet` (typed
    /// schemas of store::schema) into this existing folder; run_id = the state file's stem.
    #[arg(long)]
    pub parquet: Option<PathBuf>,
}

/// A state of one law is not run under another (`--contact-law`, `--poisson`).
fn check_law(a: &OedometerArgs, st: &DemState) -> Result<()> {
    if let Some(law) = a.contact_law {
        anyhow::ensure!(
            law == st.law,
            "{} is a state of the {} contact law (its contacts' coefficients are that law's), \
             not of --contact-law {law}: consolidate it again with --contact-law {law}",
            a.state.display(),
            st.law
        );
    }
    if let Some(nu) = a.poisson {
        anyhow::ensure!(
            st.law == ContactLaw::HertzMindlin,
            "--poisson is the hertz-mindlin law's; {} is a state of the {} law",
            a.state.display(),
            st.law
        );
        let have = st.sphere_mat.ks_kn;
        anyhow::ensure!(
            nu == have,
            "{} has Poisson's ratio {have}, not --poisson {nu} (kno, kso of its contacts are \
             frozen at creation: consolidate it again)",
            a.state.display()
        );
    }
    Ok(())
}

pub fn run(a: &OedometerArgs) -> Result<()> {
    anyhow::ensure!(
        a.gamma.is_finite() && a.gamma > 0.0,
        "--gamma {} must be a positive surface tension (N/m)",
        a.gamma
    );
    anyhow::ensure!(
        a.unb_tol.is_finite() && a.unb_tol > 0.0,
        "--unb-tol {} must be positive",
        a.unb_tol
    );
    let t0 = Instant::now();
    let st = io::read(&a.state)?;
    check_law(a, &st)?;
    let p = oedometer::packing_of(&st);
    let (net, _hygiene) = network::build_checked(
        &p,
        &NetworkOptions {
            wall_throat: WallThroat::Inscribed,
            walls: a.walls,
            gamma: a.gamma,
            ..Default::default()
        },
    )
    .with_context(|| format!("building the network of {}", a.state.display()))?;
    let schedule = if a.script_schedule {
        Schedule::Pascal(oedometer::script_schedule(&p.radii, a.gamma, 150))
    } else {
        Schedule::Normalised {
            max: a.pc_max,
            steps: a.steps,
        }
    };
    let spec = DrainageSpec {
        trapping: a.trapping,
        cascade: Cascade::PerStep,
        side: a.side,
        schedule,
        gamma: a.gamma,
        d_mean: p.mean_diameter(),
        pore_body_pressure: None,
    };
    let ev = drainage::solve(&net, &spec)?;
    let curve = porestudy::observe::curve::curve(&net, &ev)?;
    let opts = OedometerOptions {
        solver: a.solver,
        forces: ForceOptions {
            fluid_area: FluidArea::Network,
            wall_forces: a.wall_forces,
        },
        unb_tol: a.unb_tol,
        layers: a.n_layers,
        ..Default::default()
    };
    let r = oedometer::run(&st, &net, &ev, &opts)?;
    let mut out = String::from(
        "step,pc,pc_norm,sw,eps11,sigma_c_xx,sigma_c_yy,sigma_c_zz,sigma_c_xy,sigma_c_xz,sigma_c_yz,top_stress,chi_macro,chi_micro,chi_micro_identity,unbalanced,iterations,seated,unseated,solver,over_coulomb,in_tension\n",
    );
    for (m, sw) in r.steps.iter().zip(&curve.sw) {
        let s = &m.sigma_c;
        writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            m.step,
            m.pc,
            m.pc_norm,
            sw,
            m.eps11,
            s[(0, 0)],
            s[(1, 1)],
            s[(2, 2)],
            0.5 * (s[(0, 1)] + s[(1, 0)]),
            0.5 * (s[(0, 2)] + s[(2, 0)]),
            0.5 * (s[(1, 2)] + s[(2, 1)]),
            m.top_stress,
            m.chi_macro,
            m.chi_micro,
            m.chi_micro_identity,
            m.unbalanced,
            m.iterations,
            m.seated,
            m.unseated,
            m.solver_name(r.solver),
            m.over_coulomb,
            m.in_tension
        )?;
    }
    let lc = porestudy::mechanics::local_chi::local_chi(&net, &ev, &r)?;
    if let Some(dir) = &a.parquet {
        let run_id = a
            .state
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "oedometer".into());
        write_tables(dir, &run_id, &r, &curve.sw, &lc, p.box_porosity())?;
    }
    if let Some(path) = &a.layers {
        let mut t =
            String::from("step,layer,y_lo,y_hi,sw,pc,pc_local,dsig_c_yy,chi_pc,chi_pc_local\n");
        for j in 0..lc.step.len() {
            writeln!(
                t,
                "{},{},{},{},{},{},{},{},{},{}",
                lc.step[j],
                lc.layer[j],
                lc.y_lo[j],
                lc.y_hi[j],
                lc.sw[j],
                lc.pc[j],
                lc.pc_local[j],
                lc.dsig_c_yy[j],
                lc.chi_pc[j],
                lc.chi_pc_local[j]
            )?;
        }
        porestudy::store::write_atomic(path, t.as_bytes())?;
    }
    match &a.output {
        Some(o) => porestudy::store::write_atomic(o, out.as_bytes())?,
        None => std::io::stdout().write_all(out.as_bytes())?,
    }
    eprintln!(
        "oedometer ({}): {} spheres, {} pores, {} steps; E_oed = {:.4e} Pa (top stress change {} %), σ0 = {:.4e} Pa, h0 = {:.6e} m; {:.2} s",
        r.solver.name(),
        st.spheres.len(),
        net.n_pores(),
        r.steps.len(),
        r.e_oed,
        100.0 * opts.modulus_increment,
        r.sigma0,
        r.h0,
        t0.elapsed().as_secs_f64()
    );
    let chains = format!(
        "{} loaded chain spheres (one or two contacts; {:.2} % of the spheres, auto's limit {} %)",
        r.loaded_chains,
        100.0 * r.loaded_chains as f64 / st.spheres.len().max(1) as f64,
        100.0 * opts.auto_chain_fraction
    );
    if r.requested == MechSolver::Auto {
        eprintln!("  auto chose {}: {chains}", r.solver.name());
    } else if r.solver == MechSolver::QuasiStatic
        && r.loaded_chains as f64 > opts.auto_chain_fraction * st.spheres.len() as f64
    {
        eprintln!(
            "  warning: {chains}: the elastic response misses the rearrangement they drive (the loose-state swelling after breakthrough); --solver explicit or auto follows it"
        );
    }
    let checked = r
        .steps
        .iter()
        .filter(|m| m.over_coulomb + m.in_tension > 0)
        .count();
    if checked > 0 {
        eprintln!(
            "  {checked} of {} steps have contacts beyond the Coulomb limit or in tension in the elastic solution (columns over_coulomb, in_tension; most {} / {})",
            r.steps.len(),
            r.steps.iter().map(|m| m.over_coulomb).max().unwrap_or(0),
            r.steps.iter().map(|m| m.in_tension).max().unwrap_or(0)
        );
    }
    let fallbacks = r.steps.iter().filter(|m| m.fallback).count();
    if fallbacks > 0 {
        eprintln!(
            "  {fallbacks} of {} steps fell back to the explicit solver (column `solver`)",
            r.steps.len()
        );
    }
    Ok(())
}

/// The `mech_curves` and `mech_layers` tables of one run (the batches of the study runner).
fn write_tables(
    dir: &std::path::Path,
    run_id: &str,
    r: &porestudy::mechanics::oedometer::OedometerRun,
    sw: &[f64],
    lc: &porestudy::mechanics::local_chi::LocalChi,
    porosity: f64,
) -> Result<()> {
    anyhow::ensure!(
        dir.is_dir(),
        "--parquet {}: not an existing folder",
        dir.display()
    );
    let (curves, layers) =
        porestudy::runner::mech_tables::curve_and_layer_batches(run_id, r, sw, lc, porosity)?;
    use porestudy::runner::tables::{mech_curves, mech_layers};
    for (table, batch) in [
        (mech_curves::TABLE.name, &curves),
        (mech_layers::TABLE.name, &layers),
    ] {
        let path = dir.join(format!("{table}.parquet"));
        porestudy::store::write_parquet(&path, table, "oedometer", "-", batch)?;
    }
    Ok(())
}
