//! `porestudy bridge`: one pendular liquid bridge (thesis eqs. 7.1–7.6) between two spheres,
//! solved directly (shooting on the Young–Laplace equation; no tables).
use anyhow::{bail, Result};
use clap::Args;
use porestudy::pendular::{solve_pc, solve_volume, Bridge, Pair};

#[derive(Args)]
#[command(group(clap::ArgGroup::new("given").required(true).args(["pc", "volume"])))]
pub struct BridgeArgs {
    /// Radius of sphere 1 (m).
    #[arg(long)]
    pub r1: f64,
    /// Radius of sphere 2 (m).
    #[arg(long)]
    pub r2: f64,
    /// Surface gap (m); negative (overlap) is treated as contact.
    #[arg(long, allow_hyphen_values = true)]
    pub gap: f64,
    /// Imposed capillary pressure p_NW − p_W (Pa): fixed-pressure bridge (eq. 7.5).
    #[arg(long, allow_hyphen_values = true)]
    pub pc: Option<f64>,
    /// Bridge volume (m³): constant-volume bridge from contact (eq. 7.6).
    #[arg(long)]
    pub volume: Option<f64>,
    /// Contact angle (degrees).
    #[arg(long, default_value_t = 0.0)]
    pub theta: f64,
    /// Surface tension γ (N/m).
    #[arg(long, default_value_t = 0.0728)]
    pub gamma: f64,
    /// Print a CSV header and one row instead of `name = value` lines.
    #[arg(long)]
    pub csv: bool,
}

fn fields(b: &Bridge) -> Vec<(&'static str, String)> {
    vec![
        ("force", b.force.to_string()),
        ("volume", b.volume.to_string()),
        ("pc", b.pc.to_string()),
        (
            "neck_radius",
            b.neck_radius.map_or_else(String::new, |y| y.to_string()),
        ),
        ("delta1", b.delta1.to_string()),
        ("delta2", b.delta2.to_string()),
        ("area", b.area.to_string()),
        ("gap", b.gap.to_string()),
        ("rupture_distance", b.rupture_distance.to_string()),
    ]
}

pub fn run(a: &BridgeArgs) -> Result<()> {
    if !(a.theta.is_finite() && (0.0..90.0).contains(&a.theta)) {
        bail!(
            "--theta {}: contact angle must be in [0, 90) degrees",
            a.theta
        );
    }
    let pair = Pair {
        r1: a.r1,
        r2: a.r2,
        gap: a.gap,
        theta: a.theta.to_radians(),
        gamma: a.gamma,
    };
    let (b, mode) = match (a.pc, a.volume) {
        (Some(pc), None) => (solve_pc(&pair, pc), "pc"),
        (None, Some(v)) => (solve_volume(&pair, v), "volume"),
        _ => bail!("give exactly one of --pc and --volume"),
    };
    let b = b.map_err(|e| anyhow::anyhow!("bridge (given {mode}): {e}"))?;
    let f = fields(&b);
    if a.csv {
        let head: Vec<_> = f.iter().map(|(k, _)| *k).collect();
        let row: Vec<_> = f.iter().map(|(_, v)| v.as_str()).collect();
        println!("mode,{}", head.join(","));
        println!("{mode},{}", row.join(","));
    } else {
        println!("mode = {mode}");
        for (k, v) in f {
            println!("{k} = {}", if v.is_empty() { "none" } else { &v });
        }
    }
    Ok(())
}
