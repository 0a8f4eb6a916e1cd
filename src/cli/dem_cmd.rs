//! `porestudy dem import|modulus`: DEM states (mechanics::dem).
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use porestudy::mechanics::dem::quasi_static::QuasiStatic;
use porestudy::mechanics::dem::{io, Explicit, ExplicitParams, Material, WallControl, V3};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Subcommand)]
pub enum DemCmd {
    /// Import a YADE state (packing text + contacts CSV) into porestudy's DEM state format.
    Import(ImportArgs),
    /// Oedometric modulus of a state (top wall servo, other walls fixed): explicit DEM with the
    /// top goal changed by a factor, and the quasi-static elastic solve.
    Modulus(ModulusArgs),
}

#[derive(Args)]
pub struct MatArgs {
    /// Young's modulus of the contact law (Pa; thesis eq. 3.28).
    #[arg(long, default_value_t = 15e7)]
    pub young: f64,
    /// ks/kn ratio (YADE "poisson"; thesis eq. 3.29).
    #[arg(long, default_value_t = 0.4)]
    pub ks_kn: f64,
    /// Sphere friction angle (degrees).
    #[arg(long, default_value_t = 30.0)]
    pub friction: f64,
    /// Wall friction angle (degrees).
    #[arg(long, default_value_t = 0.0)]
    pub wall_friction: f64,
    /// Sphere density (kg/m³).
    #[arg(long, default_value_t = 2600.0)]
    pub density: f64,
}

#[derive(Args)]
pub struct ImportArgs {
    /// YADE packing text (`# xmin=.. … zmax=..` header = wall inner faces, `x y z r` lines).
    #[arg(long)]
    pub packing: PathBuf,
    /// YADE contacts CSV (`id1,id2,fn_x..z,fs_x..z,cp_x..z,penetration_depth,kn,ks`).
    #[arg(long)]
    pub contacts: PathBuf,
    #[command(flatten)]
    pub mat: MatArgs,
    /// Output state file.
    #[arg(short, long)]
    pub output: PathBuf,
}

#[derive(Args)]
pub struct ModulusArgs {
    /// State file (porestudy-dem-state format; see `dem import`).
    pub state: PathBuf,
    /// Factor on the top stress goal.
    #[arg(long, default_value_t = 1.01)]
    pub factor: f64,
    /// Settling iterations before the change, then iterations after it.
    #[arg(long, default_value_t = 1000)]
    pub iterations: u64,
    /// TriaxialStressController max_vel (m/s; the thesis script uses 10).
    #[arg(long, default_value_t = 10.0)]
    pub max_vel: f64,
}

pub fn run(cmd: DemCmd) -> Result<()> {
    match cmd {
        DemCmd::Import(a) => import(&a),
        DemCmd::Modulus(a) => modulus(&a),
    }
}

fn import(a: &ImportArgs) -> Result<()> {
    let sphere = Material {
        young: a.mat.young,
        ks_kn: a.mat.ks_kn,
        friction_deg: a.mat.friction,
        density: a.mat.density,
    };
    let wall = Material {
        friction_deg: a.mat.wall_friction,
        ..sphere
    };
    let st = io::read_yade(&a.packing, &a.contacts, sphere, wall)?;
    io::write(&st, &a.output)?;
    println!(
        "{}: {} spheres, {} contacts",
        a.output.display(),
        st.spheres.len(),
        st.contacts.len()
    );
    Ok(())
}

fn modulus(a: &ModulusArgs) -> Result<()> {
    let st = io::read(&a.state)?;
    let p = ExplicitParams {
        max_vel: a.max_vel,
        ..Default::default()
    };
    let t0 = Instant::now();
    let qs = QuasiStatic::new(&st, Some(3)).context("quasi-static factorisation")?;
    let t_factor = t0.elapsed().as_secs_f64();
    let mut s = Explicit::new(st, p)?;
    let goal = s.wall_stress(3);
    for w in 0..6 {
        s.set_wall_control(w, WallControl::Fixed);
    }
    s.set_wall_control(3, WallControl::Stress(goal));
    s.run(a.iterations)?;
    let h0 = s.state().walls[3].pos - s.state().walls[2].pos;
    let sig0 = s.wall_stress(3);
    s.set_wall_control(3, WallControl::Stress(goal * a.factor));
    let t1 = Instant::now();
    s.run(a.iterations)?;
    let t_expl = t1.elapsed().as_secs_f64();
    let h1 = s.state().walls[3].pos - s.state().walls[2].pos;
    let e_expl = -(s.wall_stress(3) - sig0) / (h0 / h1).ln();
    let snap0 = s.snapshot();
    let ds = goal * (a.factor - 1.0);
    let t2 = Instant::now();
    let inc = qs.solve(
        &vec![V3::zeros(); snap0.spheres.len()],
        ds * snap0.wall_area(3),
    );
    let t_solve = t2.elapsed().as_secs_f64();
    let e_qs = -ds * h0 / (-inc.du_wall);
    println!("goal_top_pa,{goal:e}");
    println!("e_oed_explicit_pa,{e_expl:e}");
    println!("e_oed_quasi_static_pa,{e_qs:e}");
    println!("unbalanced,{:e}", s.unbalanced_force());
    println!(
        "explicit_ms_per_iter,{:.4}",
        t_expl * 1e3 / a.iterations as f64
    );
    println!("qs_factor_s,{t_factor:.4}");
    println!("qs_solve_s,{t_solve:.5}");
    Ok(())
}
