//! The study file schema (TOML, serde with `deny_unknown_fields`).
//!
//! Every parameter marked "list" may be a single value or a list; lists form a Cartesian
//! product of configurations (see [`super::expand`]). Values are validated while they are
//! deserialised, so errors carry the file, line and column of the bad value.

use crate::mechanics::dem::contact_law::ContactLaw;
use serde::de::{DeserializeOwned, Error as _};
use serde::{Deserialize, Deserializer};

// The study file's enumerated values are the library's own enums (serde kebab-case names,
// the same values as the CLI flags): one definition each. The `*Spec` names remain for the
// schema's readers.
pub use crate::drainage::{Cascade as CascadeSpec, Side as SideSpec, Trapping as TrappingSpec};
pub use crate::network::{WallPlacement as WallsSpec, WallThroat as WallThroatSpec};
pub use crate::packing::OnUnreachable as OnUnreachableSpec;

/// One value or a non-empty list of values.
#[derive(Debug, Clone, PartialEq)]
pub struct OneOrMany<T>(pub Vec<T>);

impl<T> OneOrMany<T> {
    pub fn one(v: T) -> Self {
        Self(vec![v])
    }
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for OneOrMany<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        // The whole value first (a T may itself be an array, e.g. box_mm = [5, 6, 5]).
        let whole = T::deserialize(v.clone());
        match (whole, v) {
            (Ok(t), _) => Ok(Self(vec![t])),
            (Err(_), toml::Value::Array(items)) => {
                if items.is_empty() {
                    return Err(D::Error::custom("empty list: give at least one value"));
                }
                let mut out = Vec::with_capacity(items.len());
                for (i, it) in items.into_iter().enumerate() {
                    out.push(
                        T::deserialize(it)
                            .map_err(|e| D::Error::custom(format!("list item {}: {e}", i + 1)))?,
                    );
                }
                Ok(Self(out))
            }
            (Err(e), _) => Err(D::Error::custom(e)),
        }
    }
}

/// The whole study file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Dataset name: data/<name>/, reports/<name>/. Letters, digits, `-`, `_`.
    pub name: Name,
    #[serde(default)]
    pub title: Option<String>,
    /// Number of seeds (indices 0..n) or an explicit list of seed indices.
    #[serde(default)]
    pub seeds: Option<Seeds>,
    pub packing: PackingSection,
    #[serde(default)]
    pub network: NetworkSection,
    #[serde(default)]
    pub drainage: DrainageSection,
    #[serde(default)]
    pub observe: ObserveSection,
    /// The coupled oedometer drainage of every run (issue 14); absent: drainage only.
    #[serde(default)]
    pub mechanics: Option<MechanicsSection>,
    /// Pendular liquid bridges of every run (issue 15; thesis ch. 7); absent: none.
    #[serde(default)]
    pub pendular: Option<PendularSection>,
    /// Analysis options (read by `porestudy analyze`; not part of the spec hash).
    #[serde(default)]
    pub analysis: Option<AnalysisOptions>,
}

/// A dataset name.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "String")]
pub struct Name(pub String);

/// A value that a study-file type does not allow (the `try_from` of [`Name`], [`Count`],
/// [`Positive`], [`BoxMm`] and [`Porosity`]; serde adds the file and line).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValueError {
    #[error("invalid name `{0}`: use 1–64 letters, digits, `-` or `_` (it names folders)")]
    Name(String),
    #[error("n = {0}: the number of spheres must be between 1 and 10000000")]
    Count(i64),
    #[error("{0}: must be a positive finite number")]
    Positive(f64),
    #[error("box_mm = {0:?}: expected three positive edge lengths [x, y, z] in mm")]
    BoxMm(Vec<f64>),
    #[error("porosity {0} is impossible: it must lie strictly between 0 and 1")]
    Porosity(f64),
}

impl TryFrom<String> for Name {
    type Error = ValueError;
    fn try_from(s: String) -> Result<Self, ValueError> {
        if s.is_empty()
            || s.len() > 64
            || !s
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(ValueError::Name(s));
        }
        Ok(Name(s))
    }
}

/// `seeds = 100` (indices 0..99) or `seeds = [0, 5, 7]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Seeds(pub Vec<u64>);

impl<'de> Deserialize<'de> for Seeds {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match toml::Value::deserialize(d)? {
            toml::Value::Integer(n) if (1..=1_000_000).contains(&n) => {
                Ok(Seeds((0..n as u64).collect()))
            }
            toml::Value::Integer(n) => Err(D::Error::custom(format!(
                "seeds = {n}: the number of seeds must be between 1 and 1000000"
            ))),
            toml::Value::Array(a) => {
                if a.is_empty() {
                    return Err(D::Error::custom(
                        "seeds = []: empty list, give at least one seed index",
                    ));
                }
                let mut v = Vec::new();
                for x in a {
                    match x {
                        toml::Value::Integer(i) if i >= 0 => v.push(i as u64),
                        other => {
                            return Err(D::Error::custom(format!(
                                "seed index {other} must be a non-negative integer"
                            )))
                        }
                    }
                }
                let mut s = v.clone();
                s.sort_unstable();
                s.dedup();
                if s.len() != v.len() {
                    return Err(D::Error::custom("seed indices must be distinct"));
                }
                Ok(Seeds(v))
            }
            other => Err(D::Error::custom(format!(
                "seeds = {other}: expected a count (e.g. 100) or a list of seed indices"
            ))),
        }
    }
}

/// `[packing]`: generate (psd, n or box_mm, aspect, porosity) or read `files`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PackingSection {
    /// List. Built-in name (`glass-beads`), a CSV path relative to the study file, or inline
    /// `{ sizes_mm = [...], cumulative_mass = [...] }`.
    #[serde(default)]
    pub psd: Option<OneOrMany<PsdRef>>,
    /// List. Number of spheres.
    #[serde(default)]
    pub n: Option<OneOrMany<Count>>,
    /// List. Box edge lengths in mm along x, y, z (instead of `n`).
    #[serde(default)]
    pub box_mm: Option<OneOrMany<BoxMm>>,
    /// List. Aspect ratio H/L (H along y); default 1.
    #[serde(default)]
    pub aspect: Option<OneOrMany<Positive>>,
    /// List. A number (box porosity), `"densest"`, `{ box = 0.37 }` or `{ core = 0.35, margin = 2 }`.
    #[serde(default)]
    pub porosity: Option<OneOrMany<PorositySpec>>,
    /// `"fail"` (default) or `"densest"`.
    #[serde(default)]
    pub on_unreachable: Option<OnUnreachableSpec>,
    /// Packing files or globs (relative to the study file) instead of generating; each file is
    /// one sample (its index plays the role of the seed index).
    #[serde(default)]
    pub files: Option<Vec<String>>,
}

/// A PSD reference.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum PsdRef {
    Named(String),
    Inline(InlinePsd),
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InlinePsd {
    pub sizes_mm: Vec<f64>,
    pub cumulative_mass: Vec<f64>,
}

/// A positive sphere count (1 ..= 10⁷).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(try_from = "i64")]
pub struct Count(pub usize);

impl TryFrom<i64> for Count {
    type Error = ValueError;
    fn try_from(n: i64) -> Result<Self, ValueError> {
        if !(1..=10_000_000).contains(&n) {
            return Err(ValueError::Count(n));
        }
        Ok(Count(n as usize))
    }
}

/// A positive finite number.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(try_from = "f64")]
pub struct Positive(pub f64);

impl TryFrom<f64> for Positive {
    type Error = ValueError;
    fn try_from(x: f64) -> Result<Self, ValueError> {
        if !(x.is_finite() && x > 0.0) {
            return Err(ValueError::Positive(x));
        }
        Ok(Positive(x))
    }
}

/// Box edges in mm.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(try_from = "Vec<f64>")]
pub struct BoxMm(pub [f64; 3]);

impl TryFrom<Vec<f64>> for BoxMm {
    type Error = ValueError;
    fn try_from(v: Vec<f64>) -> Result<Self, ValueError> {
        if v.len() != 3 || !v.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(ValueError::BoxMm(v));
        }
        Ok(BoxMm([v[0], v[1], v[2]]))
    }
}

/// A porosity in (0, 1).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(try_from = "f64")]
pub struct Porosity(pub f64);

impl TryFrom<f64> for Porosity {
    type Error = ValueError;
    fn try_from(x: f64) -> Result<Self, ValueError> {
        if !(x.is_finite() && x > 0.0 && x < 1.0) {
            return Err(ValueError::Porosity(x));
        }
        Ok(Porosity(x))
    }
}

/// Porosity target of generated packings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PorositySpec {
    Box(f64),
    Core {
        value: f64,
        margin: f64,
    },
    Densest,
    /// DEM consolidation of a random cloud (`mechanics::dem::consolidate`; issue 13): the
    /// porosity is what the protocol reaches.
    Consolidate(ConsolidateSpec),
}

/// `porosity = { consolidate = "refd" | "fixed", stress = 1e5, friction_compaction = 15,
/// friction = 30 }`: radius growth to the confining stress (Pa) in six rigid walls at the
/// compaction friction (degrees) — kept fixed (the thesis script) or decreased ×0.9 per stage
/// (REFD, thesis §4.2.3) — then the final friction with servoed walls. Optional
/// `contact_law = "linear" | "hertz-mindlin"` and `poisson = ν` (Hertz–Mindlin) choose the
/// contact law of the consolidation (default: `[mechanics]`'s, else linear).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConsolidateSpec {
    pub refd: bool,
    pub stress: f64,
    pub friction_compaction: f64,
    pub friction: f64,
    /// The contact law, when the spec names one.
    pub contact_law: Option<ContactLaw>,
    /// Poisson's ratio of the Hertz–Mindlin law, when the spec gives one.
    pub poisson: Option<f64>,
}

impl ConsolidateSpec {
    /// Label in configuration keys, e.g. `consolidate:refd@100000,15,30`; a law named in
    /// the spec is appended (`…,30,hertz-mindlin`, and `,ν=0.3` with a poisson), so labels
    /// of specs without one are unchanged.
    pub fn label(&self) -> String {
        let mut s = format!(
            "consolidate:{}@{},{},{}",
            if self.refd { "refd" } else { "fixed" },
            self.stress,
            self.friction_compaction,
            self.friction
        );
        if let Some(l) = self.contact_law {
            s.push_str(&format!(",{l}"));
        }
        if let Some(nu) = self.poisson {
            s.push_str(&format!(",ν={nu}"));
        }
        s
    }
}

impl<'de> Deserialize<'de> for PorositySpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Tbl {
            #[serde(rename = "box")]
            bx: Option<Porosity>,
            core: Option<Porosity>,
            margin: Option<f64>,
            consolidate: Option<String>,
            stress: Option<f64>,
            friction_compaction: Option<f64>,
            friction: Option<f64>,
            contact_law: Option<String>,
            poisson: Option<f64>,
        }
        let v = toml::Value::deserialize(d)?;
        let bad = || {
            D::Error::custom(
                "porosity: expected a number (box porosity), \"densest\", { box = φ }, { core = φ, margin = 2.0 } or { consolidate = \"refd\" | \"fixed\" }",
            )
        };
        match v {
            toml::Value::Float(_) | toml::Value::Integer(_) => {
                let x = v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap_or(f64::NAN);
                Porosity::try_from(x).map(|p| PorositySpec::Box(p.0)).map_err(D::Error::custom)
            }
            toml::Value::String(s) if s == "densest" => Ok(PorositySpec::Densest),
            toml::Value::String(s) => Err(D::Error::custom(format!(
                "porosity = \"{s}\": unknown value; allowed: a number, \"densest\", {{ box = φ }}, {{ core = φ, margin = m }}"
            ))),
            t @ toml::Value::Table(_) => {
                let t = Tbl::deserialize(t).map_err(D::Error::custom)?;
                if let Some(kind) = &t.consolidate {
                    if t.bx.is_some() || t.core.is_some() || t.margin.is_some() {
                        return Err(D::Error::custom(
                            "porosity: `consolidate` takes no `box`, `core` or `margin` (the protocol sets the porosity)",
                        ));
                    }
                    let refd = match kind.as_str() {
                        "refd" => true,
                        "fixed" => false,
                        other => {
                            return Err(D::Error::custom(format!(
                                "porosity.consolidate = \"{other}\": unknown protocol; allowed: \"refd\", \"fixed\""
                            )))
                        }
                    };
                    let stress = t.stress.unwrap_or(1e5);
                    if !(stress.is_finite() && stress > 0.0) {
                        return Err(D::Error::custom(format!(
                            "porosity.stress = {stress}: the confining stress must be a positive number of Pa"
                        )));
                    }
                    let fc = t.friction_compaction.unwrap_or(15.0);
                    let f = t.friction.unwrap_or(30.0);
                    for (name, v) in [("friction_compaction", fc), ("friction", f)] {
                        if !(v.is_finite() && (0.0..90.0).contains(&v)) {
                            return Err(D::Error::custom(format!(
                                "porosity.{name} = {v}: a friction angle in degrees, 0 ≤ φ < 90"
                            )));
                        }
                    }
                    let contact_law = match &t.contact_law {
                        None => None,
                        Some(name) => Some(name.parse::<ContactLaw>().map_err(|e| {
                            D::Error::custom(format!("porosity.contact_law: {e}"))
                        })?),
                    };
                    if let Some(nu) = t.poisson {
                        if !(0.0..=0.5).contains(&nu) {
                            return Err(D::Error::custom(format!(
                                "porosity.poisson = {nu}: Poisson's ratio of the Hertz–Mindlin law, 0 ≤ ν ≤ 0.5"
                            )));
                        }
                    }
                    return Ok(PorositySpec::Consolidate(ConsolidateSpec {
                        refd,
                        stress,
                        friction_compaction: fc,
                        friction: f,
                        contact_law,
                        poisson: t.poisson,
                    }));
                }
                if t.stress.is_some()
                    || t.friction_compaction.is_some()
                    || t.friction.is_some()
                    || t.contact_law.is_some()
                    || t.poisson.is_some()
                {
                    return Err(D::Error::custom(
                        "porosity: `stress`, `friction_compaction`, `friction`, `contact_law` and `poisson` belong to { consolidate = … }",
                    ));
                }
                match (t.bx, t.core, t.margin) {
                    (Some(b), None, None) => Ok(PorositySpec::Box(b.0)),
                    (None, Some(c), m) => {
                        let margin = m.unwrap_or(2.0);
                        if !(margin.is_finite() && margin >= 0.0) {
                            return Err(D::Error::custom(format!("margin = {margin}: must be ≥ 0 (in mean diameters)")));
                        }
                        Ok(PorositySpec::Core { value: c.0, margin })
                    }
                    _ => Err(bad()),
                }
            }
            _ => Err(bad()),
        }
    }
}

/// `[network]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSection {
    /// List. `inscribed` (YADE) or `msp`.
    #[serde(default = "default_wall_throat")]
    pub wall_throat: OneOrMany<WallThroatSpec>,
    /// List. `file-box` (default) or `sphere-bounds` (YADE boundaryUseMaxMin).
    #[serde(default = "default_walls")]
    pub walls: OneOrMany<WallsSpec>,
    /// Surface tension γ in N/m (default 0.0728, water–air).
    #[serde(default = "default_gamma")]
    pub gamma: Positive,
}

impl Default for NetworkSection {
    fn default() -> Self {
        Self {
            wall_throat: default_wall_throat(),
            walls: default_walls(),
            gamma: default_gamma(),
        }
    }
}
fn default_wall_throat() -> OneOrMany<WallThroatSpec> {
    OneOrMany::one(WallThroatSpec::Inscribed)
}
fn default_walls() -> OneOrMany<WallsSpec> {
    OneOrMany::one(WallsSpec::FileBox)
}
fn default_gamma() -> Positive {
    Positive(0.0728)
}

/// `[drainage]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrainageSection {
    /// List. `with` | `without` (thesis with-trap / without-trap).
    #[serde(default = "default_trapping")]
    pub trapping: OneOrMany<TrappingSpec>,
    /// List. `open` | `closed` | `closed-throats`.
    #[serde(default = "default_side")]
    pub side: OneOrMany<SideSpec>,
    /// List. `per-step` (YADE) | `continuous`.
    #[serde(default = "default_cascade")]
    pub cascade: OneOrMany<CascadeSpec>,
    /// The imposed pc schedule.
    #[serde(default)]
    pub schedule: ScheduleSpec,
}

impl Default for DrainageSection {
    fn default() -> Self {
        Self {
            trapping: default_trapping(),
            side: default_side(),
            cascade: default_cascade(),
            schedule: ScheduleSpec::default(),
        }
    }
}
fn default_trapping() -> OneOrMany<TrappingSpec> {
    OneOrMany::one(TrappingSpec::With)
}
fn default_side() -> OneOrMany<SideSpec> {
    OneOrMany::one(SideSpec::Open)
}
fn default_cascade() -> OneOrMany<CascadeSpec> {
    OneOrMany::one(CascadeSpec::PerStep)
}

/// pc schedule: `{ pc_norm_max = 25, steps = 200 }` (p̄c = max(k·max/steps, 1e-5), k = 0..steps,
/// the YADE fixtures' schedule), `{ pc_norm = [...] }` or `{ pc = [...] }` (Pa).
#[derive(Debug, Clone, PartialEq)]
pub enum ScheduleSpec {
    Uniform { pc_norm_max: f64, steps: usize },
    PcNorm(Vec<f64>),
    Pc(Vec<f64>),
}

impl Default for ScheduleSpec {
    fn default() -> Self {
        ScheduleSpec::Uniform {
            pc_norm_max: 25.0,
            steps: 200,
        }
    }
}

impl<'de> Deserialize<'de> for ScheduleSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Tbl {
            pc_norm_max: Option<f64>,
            steps: Option<i64>,
            pc_norm: Option<Vec<f64>>,
            pc: Option<Vec<f64>>,
        }
        let t = Tbl::deserialize(d)?;
        let increasing = |v: &[f64], what: &str| -> Result<(), D::Error> {
            if v.is_empty() {
                return Err(D::Error::custom(format!("{what} = []: empty list")));
            }
            if v.iter().any(|x| !x.is_finite() || *x <= 0.0) || v.windows(2).any(|w| w[1] <= w[0]) {
                return Err(D::Error::custom(format!(
                    "{what}: values must be positive, finite and strictly increasing"
                )));
            }
            Ok(())
        };
        match (t.pc_norm_max, t.steps, t.pc_norm, t.pc) {
            (Some(m), Some(s), None, None) => {
                if !(m.is_finite() && m > 0.0) {
                    return Err(D::Error::custom(format!("pc_norm_max = {m}: must be positive")));
                }
                if !(1..=100_000).contains(&s) {
                    return Err(D::Error::custom(format!("steps = {s}: must be between 1 and 100000")));
                }
                Ok(ScheduleSpec::Uniform { pc_norm_max: m, steps: s as usize })
            }
            (None, None, Some(v), None) => {
                increasing(&v, "pc_norm")?;
                Ok(ScheduleSpec::PcNorm(v))
            }
            (None, None, None, Some(v)) => {
                increasing(&v, "pc")?;
                Ok(ScheduleSpec::Pc(v))
            }
            _ => Err(D::Error::custom(
                "schedule: give either { pc_norm_max, steps }, { pc_norm = [...] } or { pc = [...] } (Pa)",
            )),
        }
    }
}

impl ScheduleSpec {
    /// The normalised schedule p̄c (or None for an absolute `pc` list).
    pub fn pc_norm(&self) -> Option<Vec<f64>> {
        match self {
            ScheduleSpec::Uniform { pc_norm_max, steps } => Some(
                (0..=*steps)
                    .map(|k| (pc_norm_max * k as f64 / *steps as f64).max(1e-5))
                    .collect(),
            ),
            ScheduleSpec::PcNorm(v) => Some(v.clone()),
            ScheduleSpec::Pc(_) => None,
        }
    }
    /// Number of steps (rows per curve).
    pub fn len(&self) -> usize {
        match self {
            ScheduleSpec::Uniform { steps, .. } => steps + 1,
            ScheduleSpec::PcNorm(v) | ScheduleSpec::Pc(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The schedule step whose p̄c equals `x` to 1e-9 relative (how `[observe] forces_at` names
/// steps); `Err(nearest value)` when none does, `Err(NaN)` for an empty schedule.
pub fn schedule_step_of(pc_norm: &[f64], x: f64) -> Result<usize, f64> {
    let k = (0..pc_norm.len())
        .min_by(|&i, &j| (pc_norm[i] - x).abs().total_cmp(&(pc_norm[j] - x).abs()))
        .ok_or(f64::NAN)?;
    if (pc_norm[k] - x).abs() <= 1e-9 * x.abs().max(1.0) {
        Ok(k)
    } else {
        Err(pc_norm[k])
    }
}

/// `[observe]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserveSection {
    /// Number of layers along y for saturation profiles (default 10; 0 = none).
    #[serde(default = "default_layers")]
    pub layers: u32,
    /// Subdomain statistics (thesis §5.3).
    #[serde(default)]
    pub subdomains: Option<SubdomainSpec>,
    /// Write a legacy-VTK file of pore states at these p̄c values.
    #[serde(default)]
    pub vtk_at: Vec<f64>,
    /// Write the per-pore table (large).
    #[serde(default)]
    pub pores: bool,
    /// Steps (indices into the schedule) at which layers/subdomains are recorded; default all.
    #[serde(default)]
    pub at_steps: Option<Vec<usize>>,
    /// p̄c values (schedule values) at which the fluid force on every grain and wall is written
    /// (`grain_forces` table); when non-empty the per-step force sums (`force_sums`) are
    /// written too (thesis §3.3).
    #[serde(default)]
    pub forces_at: Vec<f64>,
}

impl Default for ObserveSection {
    fn default() -> Self {
        Self {
            layers: default_layers(),
            subdomains: None,
            vtk_at: Vec::new(),
            pores: false,
            at_steps: None,
            forces_at: Vec::new(),
        }
    }
}
fn default_layers() -> u32 {
    10
}

/// Subdomains: an array of centres (`grid = [4, 4, 4]`, evenly spaced inside the core of the
/// sample) and sizes (edge or diameter in mean diameters D̄).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubdomainSpec {
    pub grid: [u32; 3],
    pub sizes_dmean: Vec<Positive>,
    #[serde(default)]
    pub shape: SubdomainShape,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SubdomainShape {
    #[default]
    Cube,
    Sphere,
}

/// `[mechanics]`: after the drainage, every run drains its DEM state under oedometer conditions
/// with the fluid forces applied after each step (`mechanics::oedometer`; thesis §4.2, ch. 6):
/// one-way coupling on the frozen network (§4.1.2). Needs DEM states: generated packings with
/// `porosity = { consolidate = … }` (whose `stress` and frictions are the confining stress and
/// contact frictions) or DEM state files as packing `files` (`porestudy packing consolidate`,
/// `porestudy dem import`; recognised by their first line). The material (E, ks/kn, density) and the contact law are the consolidation's; with
/// state files they are the file's. γ is `[network] gamma`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MechanicsSection {
    /// Young's modulus of the contact law (Pa; thesis eq. 3.28: k_n = 2E·R1R2/(R1+R2)).
    pub young: f64,
    /// ks/kn of the linear law (YADE's "poisson" under FrictPhys; thesis eq. 3.29).
    pub ks_kn: f64,
    /// Contact law of the consolidations: "linear" (default; thesis eqs. 3.28–3.30) or
    /// "hertz-mindlin" (YADE's MindlinPhys without damping, hertz-mindlin.md).
    pub contact_law: ContactLaw,
    /// Poisson's ratio of the Hertz–Mindlin law (YADE's "poisson" under MindlinPhys).
    pub poisson: f64,
    /// Sphere density (kg/m³; explicit dynamics only).
    pub density: f64,
    /// Equilibrium solver of each step: "auto" (default: quasi-static unless more than 1 % of
    /// the spheres are loaded chain spheres, then explicit; `oedometer::loaded_chain_spheres`),
    /// "quasi-static", "explicit" (YADE parity) or "active-set" (incremental quasi-static with
    /// slip, opening and an explicit fallback).
    pub solver: crate::mechanics::oedometer::MechSolver,
    /// Explicit solver: unbalanced-force tolerance of each step (YADE: 0.01).
    pub unb_tol: f64,
    /// Explicit solver: non-viscous local damping (NewtonIntegrator.damping).
    pub damping: f64,
    /// Relative top-stress increment that measures the oedometric modulus E of χ^M (eq. 6.4).
    pub modulus_increment: f64,
    /// Layers along y for the local χ (thesis §6.4: 10).
    pub layers: u32,
    /// How the walls take the interfacial fluid forces: "yade" (default; YADE's facet shares,
    /// which give the lateral walls a vertical force) or "normal" (flat frictionless walls:
    /// normal forces only, the rest to the facet's grains); `mechanics::WallForces`. A list
    /// runs the oedometer once per entry: the first gives every mechanics table, each adds its
    /// rows to `mech_windows` (column `walls`), so χ is reported both ways on one packing.
    pub wall_forces: OneOrMany<crate::mechanics::WallForces>,
}

impl Default for MechanicsSection {
    fn default() -> Self {
        let c = crate::mechanics::dem::consolidate::ConsolidateParams::default();
        let o = crate::mechanics::oedometer::OedometerOptions::default();
        Self {
            young: c.young,
            ks_kn: c.ks_kn,
            contact_law: c.law,
            poisson: c.poisson,
            density: c.density,
            solver: o.solver,
            unb_tol: o.unb_tol,
            damping: o.explicit.damping,
            modulus_increment: o.modulus_increment,
            layers: o.layers as u32,
            wall_forces: OneOrMany::one(o.forces.wall_forces),
        }
    }
}

impl MechanicsSection {
    /// The first invalid field: (key, value, reason).
    pub fn invalid_field(&self) -> Option<(&'static str, String, &'static str)> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.young) {
            return Some((
                "young",
                self.young.to_string(),
                "Young's modulus must be a positive number of Pa",
            ));
        }
        if !pos(self.ks_kn) {
            return Some((
                "ks_kn",
                self.ks_kn.to_string(),
                "the ks/kn ratio must be positive",
            ));
        }
        if !(0.0..=0.5).contains(&self.poisson) {
            return Some((
                "poisson",
                self.poisson.to_string(),
                "Poisson's ratio of the Hertz–Mindlin law is in [0, 0.5]",
            ));
        }
        if !pos(self.density) {
            return Some((
                "density",
                self.density.to_string(),
                "the density must be a positive number of kg/m³",
            ));
        }
        if !pos(self.unb_tol) || self.unb_tol >= 1.0 {
            return Some((
                "unb_tol",
                self.unb_tol.to_string(),
                "the unbalanced-force tolerance is in (0, 1) (YADE: 0.01)",
            ));
        }
        if !(self.damping.is_finite() && (0.0..1.0).contains(&self.damping)) {
            return Some((
                "damping",
                self.damping.to_string(),
                "the local damping is in [0, 1)",
            ));
        }
        if !(pos(self.modulus_increment) && self.modulus_increment < 0.5) {
            return Some((
                "modulus_increment",
                self.modulus_increment.to_string(),
                "a small positive fraction of the top stress (e.g. 0.01)",
            ));
        }
        if self.layers == 0 {
            return Some(("layers", "0".into(), "at least one layer"));
        }
        None
    }
}

/// `[pendular]`: liquid bridges superposed on every run's drainage (`pendular::cycle`; thesis
/// ch. 7, research/pendular.md §4): each listed model is evaluated on the same drainage (not an
/// ensemble axis) and written to the `bridges` table; with `[mechanics]` the bridge forces
/// join the fluid forces (eq. 7.7) in the `capillary_stress` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PendularSection {
    /// Models: "fun", "pen", "fun+pen" (one or a list; default "fun+pen").
    pub models: OneOrMany<crate::pendular::cycle::Model>,
    /// Contact angle θ in degrees, in [0, 60) (thesis: 0).
    pub theta_deg: f64,
    /// Which pairs get a bridge when they become potential: "distant" (D < D_rupt(pc), YADE's
    /// createDistantMeniscii; default) or "contact" (touching pairs only).
    pub creation: CreationSpec,
}

/// Bridge creation rule (research/pendular.md D2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CreationSpec {
    #[default]
    Distant,
    Contact,
}

impl Default for PendularSection {
    fn default() -> Self {
        Self {
            models: OneOrMany::one(crate::pendular::cycle::Model::FunPen),
            theta_deg: 0.0,
            creation: CreationSpec::Distant,
        }
    }
}

impl PendularSection {
    /// The first invalid field: (key, value, reason).
    pub fn invalid_field(&self) -> Option<(&'static str, String, &'static str)> {
        if !(self.theta_deg.is_finite() && (0.0..60.0).contains(&self.theta_deg)) {
            return Some((
                "theta_deg",
                self.theta_deg.to_string(),
                "the contact angle is in [0, 60) degrees",
            ));
        }
        let mut seen = Vec::new();
        for m in &self.models.0 {
            if seen.contains(m) {
                return Some(("models", m.name().into(), "a model is listed twice"));
            }
            seen.push(*m);
        }
        None
    }
    /// The bridge options of one model.
    pub fn spec(
        &self,
        model: crate::pendular::cycle::Model,
    ) -> crate::pendular::cycle::PendularSpec {
        use crate::pendular::cycle::{Creation, PendularSpec};
        PendularSpec {
            theta: self.theta_deg.to_radians(),
            creation: match self.creation {
                CreationSpec::Distant => Creation::Distant,
                CreationSpec::Contact => Creation::Contact,
            },
            model,
        }
    }
}

/// `[analysis]`: what `porestudy analyze` computes (every key optional). Validated when the
/// study is loaded, so `study check` reports a bad option before any run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisOptions {
    /// Mean saturations at which σ(s_w) and the bias are evaluated (`"residual"` = last step).
    #[serde(deserialize_with = "de_targets")]
    pub sigma_targets: Vec<Option<f64>>,
    /// Sizes N ≥ this enter the α fit (thesis: the larger samples).
    #[serde(deserialize_with = "de_positive_f64")]
    pub fit_min_n: f64,
    /// Bias threshold for the "representative" size (thesis §5.2: 0.02): the smallest N from
    /// which on |bias| + its 95 % half-interval stays below it.
    #[serde(deserialize_with = "de_fraction")]
    pub bias_threshold: f64,
    /// p̄c values of the layer profiles.
    #[serde(deserialize_with = "de_positive_list")]
    pub layers_at: Vec<f64>,
    /// Global mean saturations at which subdomain statistics are taken (thesis: 0.4, 0.2).
    #[serde(deserialize_with = "de_fraction_list")]
    pub subsampling_at: Vec<f64>,
    /// Bootstrap resamples for intervals (10 ..= 100000).
    #[serde(deserialize_with = "de_bootstrap")]
    pub bootstrap: usize,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            sigma_targets: vec![Some(0.4), Some(0.2), None],
            fit_min_n: 1000.0,
            bias_threshold: 0.02,
            layers_at: vec![6.0, 8.0, 10.0, 15.0, 25.0],
            subsampling_at: vec![0.4, 0.2],
            bootstrap: 1000,
        }
    }
}

fn as_number(v: &toml::Value) -> Option<f64> {
    v.as_float().or(v.as_integer().map(|i| i as f64))
}

fn de_targets<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Option<f64>>, D::Error> {
    let v = toml::Value::deserialize(d)?;
    let items =
        match &v {
            toml::Value::Array(a) if !a.is_empty() => a.clone(),
            toml::Value::Array(_) => return Err(D::Error::custom(
                "sigma_targets = []: empty list; give saturations in (0, 1) and/or \"residual\"",
            )),
            other => vec![other.clone()],
        };
    items
        .iter()
        .map(|x| match (as_number(x), x.as_str()) {
            (Some(f), _) if f > 0.0 && f < 1.0 => Ok(Some(f)),
            (_, Some("residual")) => Ok(None),
            _ => Err(D::Error::custom(format!(
                "sigma_targets: target {x} is not valid: each target is a mean saturation in (0, 1) or \"residual\""
            ))),
        })
        .collect()
}

fn de_positive_f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = toml::Value::deserialize(d)?;
    match as_number(&v) {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(D::Error::custom(format!(
            "fit_min_n = {v}: expected a positive number (a sphere count)"
        ))),
    }
}

fn de_fraction<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = toml::Value::deserialize(d)?;
    match as_number(&v) {
        Some(x) if x > 0.0 && x < 1.0 => Ok(x),
        _ => Err(D::Error::custom(format!(
            "bias_threshold = {v}: expected a saturation difference strictly between 0 and 1"
        ))),
    }
}

fn de_list<'de, D: Deserializer<'de>>(
    d: D,
    key: &str,
    ok: fn(f64) -> bool,
    what: &str,
) -> Result<Vec<f64>, D::Error> {
    let v = toml::Value::deserialize(d)?;
    let items = match &v {
        toml::Value::Array(a) => a.clone(),
        other => vec![other.clone()],
    };
    items
        .iter()
        .map(|x| match as_number(x) {
            Some(f) if ok(f) => Ok(f),
            _ => Err(D::Error::custom(format!(
                "{key}: value {x}: expected {what}"
            ))),
        })
        .collect()
}

fn de_positive_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    de_list(
        d,
        "layers_at",
        |f| f.is_finite() && f > 0.0,
        "a positive p̄c",
    )
}

fn de_fraction_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    de_list(
        d,
        "subsampling_at",
        |f| f > 0.0 && f < 1.0,
        "a mean saturation in (0, 1)",
    )
}

fn de_bootstrap<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    let v = toml::Value::deserialize(d)?;
    match v.as_integer() {
        Some(b) if (10..=100_000).contains(&b) => Ok(b as usize),
        _ => Err(D::Error::custom(format!(
            "bootstrap = {v}: expected an integer in 10..=100000"
        ))),
    }
}
