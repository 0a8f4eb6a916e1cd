//! Packing-generation benchmark (harness = false): prints markdown tables.
//!
//!     cargo bench --no-default-features --bench packing            # everything
//!     PACKING_BENCH=gen10k cargo bench --no-default-features --bench packing
//!
//! Cases (comma-separated in `PACKING_BENCH` or as arguments): `gen10k`, `gen40k` (box-porosity
//! targets 0.368 / 0.360 and Densest, one seed), `seeds4000` (10 seeds at N = 4000, cube,
//! box target 0.374 and Densest, next to YADE's N4000), `quick` (N = 2000, 3 seeds).

use porestudy::packing::{
    self, info, GenerateSpec, OnUnreachable, PorosityTarget, Psd, SampleSize,
};
use std::path::Path;
use std::time::Instant;

const MARGIN: f64 = 2.0;

fn spec(n: usize, target: PorosityTarget) -> GenerateSpec {
    GenerateSpec {
        psd: Psd::glass_beads(),
        size: SampleSize::Count(n),
        aspect: 1.0,
        porosity: target,
        on_unreachable: OnUnreachable::Densest,
    }
}

fn label(t: &PorosityTarget) -> String {
    match t {
        PorosityTarget::Box(p) => format!("box {p}"),
        PorosityTarget::Core { value, margin } => format!("core {value} ({margin} D̄)"),
        PorosityTarget::Densest => "densest".into(),
    }
}

fn header() {
    println!("| N | target | seed | time s | box φ | core φ ({MARGIN} D̄) | max overlap % | Z | Z non-rattlers | rattlers % |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
}

fn row(n: usize, t: &PorosityTarget, seed: u64) -> (f64, info::PackingInfo) {
    let t0 = Instant::now();
    let p = match packing::generate(&spec(n, t.clone()), seed) {
        Ok(p) => p,
        Err(e) => {
            println!("| {n} | {} | {seed} | error: {e} |", label(t));
            return (f64::NAN, info::describe(&empty(), MARGIN));
        }
    };
    let secs = t0.elapsed().as_secs_f64();
    let i = info::describe(&p, MARGIN);
    println!(
        "| {} | {} | {} | {:.2} | {:.4} | {:.4} | {:.3} | {:.3} | {:.3} | {:.1} |",
        p.len(),
        label(t),
        seed,
        secs,
        i.box_porosity,
        i.core_porosity.unwrap_or(f64::NAN),
        i.max_overlap * 100.0,
        i.coordination,
        i.coordination_non_rattlers,
        i.rattler_fraction * 100.0
    );
    (secs, i)
}

fn empty() -> packing::Packing {
    packing::Packing {
        bbox: packing::Aabb::new([0.0; 3], [1.0; 3]),
        centers: vec![],
        radii: vec![],
    }
}

fn seeds(n: usize, count: u64, targets: &[PorosityTarget]) {
    header();
    for t in targets {
        let mut acc = Vec::new();
        for seed in 1..=count {
            let (secs, i) = row(n, t, seed);
            if secs.is_finite() {
                acc.push((secs, i));
            }
        }
        if !acc.is_empty() {
            let m = acc.len() as f64;
            let mean =
                |f: &dyn Fn(&(f64, info::PackingInfo)) -> f64| acc.iter().map(f).sum::<f64>() / m;
            let sd = |f: &dyn Fn(&(f64, info::PackingInfo)) -> f64| {
                let mu = mean(f);
                (acc.iter().map(|x| (f(x) - mu).powi(2)).sum::<f64>() / (m - 1.0).max(1.0)).sqrt()
            };
            let core = |x: &(f64, info::PackingInfo)| x.1.core_porosity.unwrap_or(f64::NAN);
            println!(
                "| {n} | {} | mean ± sd of {} | {:.2} | {:.4} ± {:.4} | {:.4} ± {:.4} | {:.3} (max) | {:.3} ± {:.3} | {:.3} | {:.1} |",
                label(t),
                acc.len(),
                mean(&|x| x.0),
                mean(&|x| x.1.box_porosity),
                sd(&|x| x.1.box_porosity),
                mean(&core),
                sd(&core),
                acc.iter().map(|x| x.1.max_overlap).fold(0.0, f64::max) * 100.0,
                mean(&|x| x.1.coordination),
                sd(&|x| x.1.coordination),
                mean(&|x| x.1.coordination_non_rattlers),
                mean(&|x| x.1.rattler_fraction) * 100.0
            );
        }
    }
}

fn yade(n: usize) {
    let path = format!(
        "{}/tests/fixtures/yade/packing_N{n}.txt",
        env!("CARGO_MANIFEST_DIR")
    );
    match packing::io::read(Path::new(&path)) {
        Ok(p) => {
            let i = info::describe(&p, MARGIN);
            println!(
                "| {} | YADE N{n} fixture (REFD DEM) | 1 | – | {:.4} | {:.4} | {:.3} | {:.3} | {:.3} | {:.1} |",
                p.len(),
                i.box_porosity,
                i.core_porosity.unwrap_or(f64::NAN),
                i.max_overlap * 100.0,
                i.coordination,
                i.coordination_non_rattlers,
                i.rattler_fraction * 100.0
            );
        }
        Err(e) => println!("| {n} | YADE N{n} fixture | – | unreadable: {e} |"),
    }
}

fn main() {
    let mut cases: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    if let Ok(v) = std::env::var("PACKING_BENCH") {
        cases.extend(
            v.split(',')
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty()),
        );
    }
    if cases.is_empty() {
        cases = vec!["gen10k".into(), "gen40k".into(), "seeds4000".into()];
    }
    for c in &cases {
        match c.as_str() {
            "gen10k" => {
                println!("\n### Generation, N = 10,000, cube (glass-beads PSD)\n");
                header();
                row(10_000, &PorosityTarget::Box(0.368), 1);
                row(10_000, &PorosityTarget::Densest, 1);
            }
            "gen40k" => {
                println!("\n### Generation, N = 40,000, cube (glass-beads PSD)\n");
                header();
                row(40_000, &PorosityTarget::Box(0.360), 1);
                row(40_000, &PorosityTarget::Densest, 1);
            }
            "seeds4000" => {
                println!("\n### N = 4,000, cube, 10 seeds\n");
                seeds(
                    4000,
                    10,
                    &[PorosityTarget::Box(0.374), PorosityTarget::Densest],
                );
                yade(4000);
            }
            "quick" => {
                println!("\n### Quick: N = 2,000, cube, 3 seeds\n");
                seeds(
                    2000,
                    3,
                    &[PorosityTarget::Box(0.38), PorosityTarget::Densest],
                );
            }
            "bench" => {}
            other => eprintln!("unknown case `{other}` (gen10k, gen40k, seeds4000, quick)"),
        }
    }
}
