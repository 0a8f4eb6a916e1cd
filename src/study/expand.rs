//! Expansion of a study into configurations and runs; semantic validation.

use super::keys::StableKey;
use super::schema::*;
use super::{fnv1a, locate, splitmix64, Study, StudyError};
use crate::packing::{GenerateSpec, OnUnreachable, PorosityTarget, Psd, SampleSize};
use std::path::PathBuf;
use std::sync::Arc;

/// Where a run's packing comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum PackingSource {
    Generate(GenerateSpec),
    /// A packing file (sample index = position in the expanded file list).
    Files(Vec<PathBuf>),
}

/// One configuration: a point of the Cartesian product of all list-valued parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub id: usize,
    pub packing: PackingSource,
    /// Generated packings: DEM consolidation of a random cloud instead of the jamming
    /// generator (`porosity = { consolidate = … }`).
    pub consolidate: Option<ConsolidateSpec>,
    /// Human-readable labels of the packing parameters (psd, n, box, aspect, porosity).
    pub psd_label: String,
    pub n_label: String,
    pub aspect: f64,
    pub porosity_label: String,
    pub wall_throat: WallThroatSpec,
    pub walls: WallsSpec,
    pub gamma: f64,
    pub trapping: TrappingSpec,
    pub side: SideSpec,
    pub cascade: CascadeSpec,
    /// Canonical key of the packing parameters: runs with equal key and seed share a packing.
    pub packing_key: String,
    /// Canonical key of the whole configuration.
    pub key: String,
}

/// One run: a configuration and a sample (seed) index.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Stable id `c<config>-s<seed index>`, e.g. `c003-s0042`.
    pub run_id: String,
    pub config: Arc<Config>,
    pub seed_index: u64,
    /// Seed of the packing generator: hash of (study name, packing key, seed index), so the
    /// open- and closed-side runs of one seed drain the same packing.
    pub packing_seed: u64,
}

impl RunSpec {
    /// The packing file of a file-based run.
    pub fn packing_file(&self) -> Option<&PathBuf> {
        match &self.config.packing {
            PackingSource::Files(f) => f.get(self.seed_index as usize),
            PackingSource::Generate(_) => None,
        }
    }
}

fn invalid(
    study: &Study,
    text: &str,
    section: &str,
    key: &str,
    value: String,
    reason: String,
) -> StudyError {
    StudyError::Invalid {
        file: study.source.clone(),
        line: locate(text, section, key),
        key: if section.is_empty() {
            key.to_string()
        } else {
            format!("{section}.{key}")
        },
        value,
        reason,
    }
}

fn resolve_psd(study: &Study, text: &str, r: &PsdRef) -> Result<Psd, StudyError> {
    match r {
        PsdRef::Named(name) => {
            if let Some(p) = Psd::builtin(name) {
                return Ok(p);
            }
            let path = study.base_dir.join(name);
            if name.ends_with(".csv") {
                if !path.exists() {
                    return Err(invalid(
                        study,
                        text,
                        "packing",
                        "psd",
                        format!("\"{name}\""),
                        format!("file {} does not exist", path.display()),
                    ));
                }
                return Psd::from_csv(&path).map_err(|e| {
                    invalid(
                        study,
                        text,
                        "packing",
                        "psd",
                        format!("\"{name}\""),
                        e.to_string(),
                    )
                });
            }
            Err(invalid(
                study,
                text,
                "packing",
                "psd",
                format!("\"{name}\""),
                format!(
                    "unknown PSD; allowed: {} or a path to a .csv file",
                    Psd::BUILTIN.join(", ")
                ),
            ))
        }
        PsdRef::Inline(p) => Psd::new(
            "inline",
            p.sizes_mm.iter().map(|d| d * 1e-3).collect(),
            p.cumulative_mass.clone(),
        )
        .map_err(|e| invalid(study, text, "packing", "psd", "{ … }".into(), e.to_string())),
    }
}

/// A DEM state file (`mechanics::dem::io` format, written by `porestudy packing consolidate`
/// and `porestudy dem import`), recognised by its first line `porestudy-dem-state` whatever
/// its extension: read as a packing plus its walls and contacts.
pub fn is_state_file(p: &std::path::Path) -> bool {
    use std::io::Read;
    const MAGIC: &[u8] = b"porestudy-dem-state";
    let mut head = [0u8; MAGIC.len()];
    std::fs::File::open(p)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && head == MAGIC
}

fn expand_files(study: &Study, text: &str, files: &[String]) -> Result<Vec<PathBuf>, StudyError> {
    if files.is_empty() {
        return Err(invalid(
            study,
            text,
            "packing",
            "files",
            "[]".into(),
            "empty list: give at least one file or glob".into(),
        ));
    }
    let mut out = Vec::new();
    for f in files {
        let pat = study.base_dir.join(f);
        let pat_s = pat.display().to_string();
        let mut matched: Vec<PathBuf> = glob::glob(&pat_s)
            .map_err(|e| {
                invalid(
                    study,
                    text,
                    "packing",
                    "files",
                    format!("\"{f}\""),
                    format!("bad glob: {e}"),
                )
            })?
            .filter_map(Result::ok)
            .collect();
        matched.sort();
        if matched.is_empty() {
            return Err(invalid(
                study,
                text,
                "packing",
                "files",
                format!("\"{f}\""),
                format!("no file matches {pat_s}"),
            ));
        }
        out.extend(matched);
    }
    Ok(out)
}

/// Maps a failure of [`crate::packing::generate::validate`] to the study key it comes from,
/// with the value as the study gives it.
fn check_generate(
    study: &Study,
    text: &str,
    spec: &GenerateSpec,
    (psd, n, aspect, por): (&str, &str, f64, &PorositySpec),
) -> Result<(), StudyError> {
    use crate::packing::PackingError;
    let Err(e) = crate::packing::generate::validate(spec) else {
        return Ok(());
    };
    let by_box = matches!(spec.size, SampleSize::Box(_));
    let size_key = if by_box { "box_mm" } else { "n" };
    let por_value = match por {
        PorositySpec::Box(v) => format!("{v}"),
        PorositySpec::Core { value, margin } => format!("{{ core = {value}, margin = {margin} }}"),
        PorositySpec::Densest => "\"densest\"".into(),
        PorositySpec::Consolidate(c) => c.label(),
    };
    let (key, value, reason) = match &e {
        PackingError::Spec {
            field,
            value,
            reason,
        } => {
            let key = if field.starts_with("porosity") {
                "porosity"
            } else if field == "aspect" {
                "aspect"
            } else {
                size_key
            };
            let shown = match key {
                "porosity" => por_value,
                "aspect" => format!("{aspect}"),
                _ => n.to_string(),
            };
            let reason = if key == "porosity" || key == "aspect" {
                reason.clone()
            } else {
                format!("{field} = {value}: {reason}")
            };
            (key, shown, reason)
        }
        other => ("psd", format!("\"{psd}\""), other.to_string()),
    };
    Err(invalid(study, text, "packing", key, value, reason))
}

/// Semantic checks that need more than one field (called by `Study::parse`).
pub(super) fn validate(study: &Study, text: &str) -> Result<(), StudyError> {
    let cfgs = configs(study, text)?;
    if let Some(pen) = &study.file.pendular {
        if let Some((key, value, reason)) = pen.invalid_field() {
            return Err(invalid(study, text, "pendular", key, value, reason.into()));
        }
    }
    if let Some(m) = &study.file.mechanics {
        if let Some((key, value, reason)) = m.invalid_field() {
            return Err(invalid(study, text, "mechanics", key, value, reason.into()));
        }
        // The oedometer needs a DEM state (walls, contacts with their forces) per packing.
        for c in &cfgs {
            let ok = match &c.packing {
                PackingSource::Generate(_) => c.consolidate.is_some(),
                PackingSource::Files(list) => list.iter().all(|f| is_state_file(f)),
            };
            if !ok {
                let (key, value) = match &c.packing {
                    PackingSource::Generate(_) => ("porosity", c.porosity_label.clone()),
                    PackingSource::Files(list) => (
                        "files",
                        list.iter()
                            .find(|f| !is_state_file(f))
                            .map(|f| f.display().to_string())
                            .unwrap_or_default(),
                    ),
                };
                return Err(invalid(
                    study,
                    text,
                    "packing",
                    key,
                    value,
                    "[mechanics] needs DEM states: generate with porosity = { consolidate = \"refd\" | \"fixed\" } or read DEM state files (written by porestudy packing consolidate or porestudy dem import)".into(),
                ));
            }
        }
    }
    let o = &study.file.observe;
    let steps = study.file.drainage.schedule.len();
    if let Some(at) = &o.at_steps {
        if let Some(bad) = at.iter().find(|&&k| k >= steps) {
            return Err(invalid(
                study,
                text,
                "observe",
                "at_steps",
                format!("{at:?}"),
                format!(
                    "step {bad} does not exist: the schedule has steps 0..={}",
                    steps.saturating_sub(1)
                ),
            ));
        }
    }
    if let Some(sd) = &o.subdomains {
        if sd.grid.contains(&0) || sd.sizes_dmean.is_empty() {
            return Err(invalid(
                study,
                text,
                "observe",
                "subdomains",
                format!(
                    "{{ grid = {:?}, sizes_dmean = [{} sizes] }}",
                    sd.grid,
                    sd.sizes_dmean.len()
                ),
                "the grid needs at least one centre per axis and sizes_dmean at least one size"
                    .into(),
            ));
        }
    }
    if let Some(v) = o.vtk_at.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(invalid(
            study,
            text,
            "observe",
            "vtk_at",
            format!("{v}"),
            "VTK output pressures are positive p̄c values".into(),
        ));
    }
    if !o.forces_at.is_empty() {
        // forces_at names schedule steps by their p̄c (runner::force_tables): check them now,
        // not after the runs have started.
        let sched = &study.file.drainage.schedule;
        let Some(values) = sched.pc_norm() else {
            return Err(invalid(
                study,
                text,
                "observe",
                "forces_at",
                format!("{:?}", o.forces_at),
                "forces_at needs a p̄c schedule ({ pc_norm_max, steps } or { pc_norm = [...] }); with an absolute pc schedule the p̄c of a step depends on each packing".into(),
            ));
        };
        for &x in &o.forces_at {
            if let Err(near) = super::schema::schedule_step_of(&values, x) {
                return Err(invalid(
                    study,
                    text,
                    "observe",
                    "forces_at",
                    format!("{x}"),
                    format!("not a p̄c value of the schedule (nearest {near})"),
                ));
            }
        }
    }
    Ok(())
}

/// The hashed text of an inline PSD: `[d1, d2, …][c1, c2, …]`, each number in Rust's shortest
/// round-trip form with a decimal point (`1e-5` → `1e-5`, `2` → `2.0`) — the text of the
/// first datasets (`Debug` of the two vectors), written out so that it cannot drift.
fn inline_psd_text(sizes: &[f64], cumm: &[f64]) -> String {
    let list = |v: &[f64]| {
        let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
        format!("[{}]", items.join(", "))
    };
    format!("{}{}", list(sizes), list(cumm))
}

fn porosity_label(p: &PorositySpec) -> String {
    match p {
        PorositySpec::Box(v) => format!("box:{v}"),
        PorositySpec::Core { value, margin } => format!("core:{value}@{margin}"),
        PorositySpec::Densest => "densest".into(),
        PorositySpec::Consolidate(c) => c.label(),
    }
}

/// All configurations of the study, in a fixed order (packing axes outermost).
pub fn configs(study: &Study, text: &str) -> Result<Vec<Config>, StudyError> {
    let f = &study.file;
    let p = &f.packing;
    // Packing alternatives: (source, psd label, n label, aspect, porosity label).
    #[allow(clippy::type_complexity)]
    let mut packs: Vec<(
        PackingSource,
        String,
        String,
        f64,
        String,
        Option<ConsolidateSpec>,
    )> = Vec::new();
    if let Some(files) = &p.files {
        for (k, present) in [
            ("psd", p.psd.is_some()),
            ("n", p.n.is_some()),
            ("box_mm", p.box_mm.is_some()),
            ("porosity", p.porosity.is_some()),
            ("aspect", p.aspect.is_some()),
        ] {
            if present {
                return Err(invalid(
                    study,
                    text,
                    "packing",
                    k,
                    "…".into(),
                    "not allowed together with `files` (packings are read, not generated)".into(),
                ));
            }
        }
        if f.seeds.is_some() {
            return Err(invalid(
                study,
                text,
                "",
                "seeds",
                "…".into(),
                "not allowed with packing `files`: each file is one sample".into(),
            ));
        }
        let list = expand_files(study, text, files)?;
        packs.push((
            PackingSource::Files(list),
            "file".into(),
            "file".into(),
            0.0,
            "file".into(),
            None,
        ));
    } else {
        if f.seeds.is_none() {
            return Err(invalid(
                study,
                text,
                "",
                "seeds",
                "(missing)".into(),
                "generated packings need `seeds = <count>` or a list of seed indices".into(),
            ));
        }
        let sizes: Vec<(SampleSize, String)> =
            match (&p.n, &p.box_mm) {
                (Some(n), None) => {
                    n.0.iter()
                        .map(|c| (SampleSize::Count(c.0), c.0.to_string()))
                        .collect()
                }
                (None, Some(b)) => {
                    b.0.iter()
                        .map(|b| {
                            (
                                SampleSize::Box([b.0[0] * 1e-3, b.0[1] * 1e-3, b.0[2] * 1e-3]),
                                format!("{}x{}x{}mm", b.0[0], b.0[1], b.0[2]),
                            )
                        })
                        .collect()
                }
                (Some(_), Some(_)) => {
                    return Err(invalid(
                        study,
                        text,
                        "packing",
                        "box_mm",
                        "…".into(),
                        "give either `n` or `box_mm`, not both".into(),
                    ))
                }
                (None, None) => return Err(invalid(
                    study,
                    text,
                    "packing",
                    "n",
                    "(missing)".into(),
                    "generated packings need `n` (number of spheres) or `box_mm`, or give `files`"
                        .into(),
                )),
            };
        let psds: Vec<(Psd, String)> = match &p.psd {
            Some(list) => {
                let mut v = Vec::new();
                for r in &list.0 {
                    let psd = resolve_psd(study, text, r)?;
                    let label = match r {
                        PsdRef::Named(n) => n.clone(),
                        PsdRef::Inline(_) => format!(
                            "inline:{:016x}",
                            fnv1a(inline_psd_text(&psd.sizes, &psd.cumm).as_bytes())
                        ),
                    };
                    v.push((psd, label));
                }
                v
            }
            None => vec![(Psd::glass_beads(), "glass-beads".into())],
        };
        if p.box_mm.is_some() && p.aspect.is_some() {
            return Err(invalid(
                study,
                text,
                "packing",
                "aspect",
                "…".into(),
                "not used with `box_mm` (the box edges fix the aspect ratio); remove it".into(),
            ));
        }
        let aspects: Vec<f64> = p
            .aspect
            .as_ref()
            .map(|a| a.0.iter().map(|x| x.0).collect())
            .unwrap_or_else(|| vec![1.0]);
        let porosities: Vec<PorositySpec> = p
            .porosity
            .as_ref()
            .map(|v| v.0.clone())
            .unwrap_or_else(|| vec![PorositySpec::Densest]);
        let on_unreachable: OnUnreachable = p.on_unreachable.unwrap_or_default();
        for (psd, plabel) in &psds {
            for (size, nlabel) in &sizes {
                for &aspect in &aspects {
                    for por in &porosities {
                        let porosity = match *por {
                            PorositySpec::Box(v) => PorosityTarget::Box(v),
                            PorositySpec::Core { value, margin } => {
                                PorosityTarget::Core { value, margin }
                            }
                            // The generator's checks (n, box ≥ 2 d_max …) still apply; the
                            // porosity is the consolidation's (Config::consolidate).
                            PorositySpec::Densest | PorositySpec::Consolidate(_) => {
                                PorosityTarget::Densest
                            }
                        };
                        let spec = GenerateSpec {
                            psd: psd.clone(),
                            size: size.clone(),
                            aspect,
                            porosity,
                            on_unreachable,
                        };
                        // The generator's own checks (porosity range, aspect range, sphere
                        // count, box ≥ 2 d_max …), run now so that `study check` and the
                        // loading of a study fail before any run.
                        check_generate(study, text, &spec, (plabel, nlabel, aspect, por))?;
                        packs.push((
                            PackingSource::Generate(spec),
                            plabel.clone(),
                            nlabel.clone(),
                            aspect,
                            porosity_label(por),
                            match por {
                                PorositySpec::Consolidate(c) => Some(*c),
                                _ => None,
                            },
                        ));
                    }
                }
            }
        }
    }
    let n = &f.network;
    let d = &f.drainage;
    let mut out = Vec::new();
    for (src, plabel, nlabel, aspect, porl, consolidate) in &packs {
        let packing_key = format!(
            "psd={plabel};n={nlabel};aspect={aspect};porosity={porl};on_unreachable={}",
            p.on_unreachable.unwrap_or_default().key()
        );
        for &wall_throat in &n.wall_throat.0 {
            for &walls in &n.walls.0 {
                for &trapping in &d.trapping.0 {
                    for &side in &d.side.0 {
                        for &cascade in &d.cascade.0 {
                            let key = format!(
                                "{packing_key};wall_throat={};walls={};gamma={};trapping={};side={};cascade={}",
                                wall_throat.key(),
                                walls.key(),
                                n.gamma.0,
                                trapping.key(),
                                side.key(),
                                cascade.key()
                            );
                            out.push(Config {
                                id: out.len(),
                                packing: src.clone(),
                                consolidate: *consolidate,
                                psd_label: plabel.clone(),
                                n_label: nlabel.clone(),
                                aspect: *aspect,
                                porosity_label: porl.clone(),
                                wall_throat,
                                walls,
                                gamma: n.gamma.0,
                                trapping,
                                side,
                                cascade,
                                packing_key: packing_key.clone(),
                                key,
                            });
                        }
                    }
                }
            }
        }
    }
    Ok(out)
}

/// Every run of the study, grouped so that runs sharing a packing are adjacent:
/// ordered by (packing alternative, seed index, configuration).
pub fn runs(study: &Study) -> Result<Vec<RunSpec>, StudyError> {
    let cfgs: Vec<Arc<Config>> = configs(study, "")?.into_iter().map(Arc::new).collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < cfgs.len() {
        let mut j = i;
        while j < cfgs.len() && cfgs[j].packing_key == cfgs[i].packing_key {
            j += 1;
        }
        let seeds: Vec<u64> = match &cfgs[i].packing {
            PackingSource::Files(f) => (0..f.len() as u64).collect(),
            PackingSource::Generate(_) => study
                .file
                .seeds
                .as_ref()
                .map(|s| s.0.clone())
                .unwrap_or_default(),
        };
        for &s in &seeds {
            let packing_seed = splitmix64(
                fnv1a(format!("{}|{}", study.name(), cfgs[i].packing_key).as_bytes())
                    ^ splitmix64(s),
            );
            for c in &cfgs[i..j] {
                out.push(RunSpec {
                    run_id: format!("c{:03}-s{:04}", c.id, s),
                    config: c.clone(),
                    seed_index: s,
                    packing_seed,
                });
            }
        }
        i = j;
    }
    Ok(out)
}

/// The i-th of n deterministic slices (0-based i), cut at packing-group boundaries so that a
/// shard generates each of its packings once.
pub fn shard(runs: &[RunSpec], i: usize, n: usize) -> Vec<RunSpec> {
    // Groups of adjacent runs that share (packing key, seed).
    let mut groups: Vec<std::ops::Range<usize>> = Vec::new();
    let mut a = 0;
    for b in 1..=runs.len() {
        if b == runs.len()
            || runs[b].packing_seed != runs[a].packing_seed
            || runs[b].seed_index != runs[a].seed_index
        {
            groups.push(a..b);
            a = b;
        }
    }
    groups
        .into_iter()
        .enumerate()
        .filter(|(g, _)| g % n == i)
        .flat_map(|(_, r)| runs[r].iter().cloned())
        .collect()
}
