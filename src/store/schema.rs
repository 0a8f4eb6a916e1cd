//! The dataset tables, defined once (ARCHITECTURE.md §6): one module per table with a typed
//! constant per column and the table's column list ([`TableDef`]). The runner writes every
//! table through [`Batch`], which accepts only that table's columns with their declared types
//! and builds the Arrow schema from the definition; readers (`analysis::load`) name columns
//! through the same constants.
//!
//! Adding a table: a module here (columns + `TABLE`), an entry in [`ALL`], and one compute
//! stage in `runner::pipeline` that returns its batch.
//!
//! Column types: `F64` (finite, non-null: a non-finite value is an error), `F64OrNull`
//! (NaN/±∞ become nulls: "never", or undefined in a mode), `U32`, `U64`, `Utf8` (non-null).

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array};
use arrow_schema::{ArrowError, DataType, Field, Schema};
use std::marker::PhantomData;
use std::sync::Arc;

/// Arrow type of a column (a `Copy` mirror of the `DataType`s used).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    Float64,
    UInt32,
    UInt64,
    Utf8,
}

impl Ty {
    pub fn arrow(self) -> DataType {
        match self {
            Ty::Float64 => DataType::Float64,
            Ty::UInt32 => DataType::UInt32,
            Ty::UInt64 => DataType::UInt64,
            Ty::Utf8 => DataType::Utf8,
        }
    }
}

/// Untyped definition of one column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColDef {
    pub name: &'static str,
    pub ty: Ty,
    pub nullable: bool,
}

/// A table: its folder name under the dataset and its columns, in file order.
#[derive(Debug, Clone, Copy)]
pub struct TableDef {
    pub name: &'static str,
    pub columns: &'static [ColDef],
}

impl TableDef {
    /// The Arrow schema of the table's part files.
    pub fn schema(&self) -> Schema {
        Schema::new(
            self.columns
                .iter()
                .map(|c| Field::new(c.name, c.ty.arrow(), c.nullable))
                .collect::<Vec<_>>(),
        )
    }
    pub fn column(&self, name: &str) -> Option<&ColDef> {
        self.columns.iter().find(|c| c.name == name)
    }
}

/// Value kinds of typed columns.
pub trait Kind {
    type Item;
    const TY: Ty;
    const NULLABLE: bool;
    /// The Arrow array, or the reason the values are not allowed.
    fn array(name: &str, v: Vec<Self::Item>) -> Result<ArrayRef, String>;
}

pub struct F64;
pub struct F64OrNull;
pub struct U32;
pub struct U64;
pub struct Utf8;

impl Kind for F64 {
    type Item = f64;
    const TY: Ty = Ty::Float64;
    const NULLABLE: bool = false;
    fn array(name: &str, v: Vec<f64>) -> Result<ArrayRef, String> {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("column {name} row {i} is {} (not finite)", v[i]));
        }
        Ok(Arc::new(Float64Array::from(v)))
    }
}
impl Kind for F64OrNull {
    type Item = f64;
    const TY: Ty = Ty::Float64;
    const NULLABLE: bool = true;
    fn array(_: &str, v: Vec<f64>) -> Result<ArrayRef, String> {
        let a: Float64Array = v.into_iter().map(|x| x.is_finite().then_some(x)).collect();
        Ok(Arc::new(a))
    }
}
impl Kind for U32 {
    type Item = u32;
    const TY: Ty = Ty::UInt32;
    const NULLABLE: bool = false;
    fn array(_: &str, v: Vec<u32>) -> Result<ArrayRef, String> {
        Ok(Arc::new(UInt32Array::from(v)))
    }
}
impl Kind for U64 {
    type Item = u64;
    const TY: Ty = Ty::UInt64;
    const NULLABLE: bool = false;
    fn array(_: &str, v: Vec<u64>) -> Result<ArrayRef, String> {
        Ok(Arc::new(UInt64Array::from(v)))
    }
}
impl Kind for Utf8 {
    type Item = String;
    const TY: Ty = Ty::Utf8;
    const NULLABLE: bool = false;
    fn array(_: &str, v: Vec<String>) -> Result<ArrayRef, String> {
        Ok(Arc::new(StringArray::from(v)))
    }
}

/// A typed column: its name and value kind.
pub struct Col<K> {
    pub name: &'static str,
    kind: PhantomData<K>,
}

impl<K> Clone for Col<K> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<K> Copy for Col<K> {}

impl<K: Kind> Col<K> {
    pub const fn new(name: &'static str) -> Self {
        Col {
            name,
            kind: PhantomData,
        }
    }
    pub const fn def(self) -> ColDef {
        ColDef {
            name: self.name,
            ty: K::TY,
            nullable: K::NULLABLE,
        }
    }
}

/// Builder of one part file's batch: every column of the table exactly once, values of the
/// declared kind, equal lengths. Columns may be set in any order; the batch has the table's.
pub struct Batch {
    table: &'static TableDef,
    rows: Option<usize>,
    arrays: Vec<Option<ArrayRef>>,
    error: Option<String>,
}

impl Batch {
    pub fn new(table: &'static TableDef) -> Self {
        Batch {
            table,
            rows: None,
            arrays: vec![None; table.columns.len()],
            error: None,
        }
    }

    fn fail(&mut self, msg: String) {
        self.error
            .get_or_insert_with(|| format!("table {}: {msg}", self.table.name));
    }

    /// Sets a column.
    pub fn set<K: Kind>(mut self, col: Col<K>, values: Vec<K::Item>) -> Self {
        let Some(i) = self.table.columns.iter().position(|c| c.name == col.name) else {
            self.fail(format!("column {} is not part of the table", col.name));
            return self;
        };
        if self.table.columns[i] != col.def() {
            self.fail(format!("column {} is defined with another type", col.name));
            return self;
        }
        if self.arrays[i].is_some() {
            self.fail(format!("column {} set twice", col.name));
            return self;
        }
        let n = values.len();
        match self.rows {
            None => self.rows = Some(n),
            Some(m) if m != n => {
                self.fail(format!("column {} has {n} rows, expected {m}", col.name));
            }
            _ => {}
        }
        match K::array(col.name, values) {
            Ok(a) => self.arrays[i] = Some(a),
            Err(e) => self.fail(e),
        }
        self
    }

    /// Sets a string column repeating one value over `n` rows.
    pub fn set_str(self, col: Col<Utf8>, value: &str, n: usize) -> Self {
        self.set(col, vec![value.to_string(); n])
    }

    pub fn finish(self) -> Result<RecordBatch, ArrowError> {
        if let Some(e) = self.error {
            return Err(ArrowError::InvalidArgumentError(e));
        }
        let mut arrays = Vec::with_capacity(self.arrays.len());
        for (c, a) in self.table.columns.iter().zip(self.arrays) {
            arrays.push(a.ok_or_else(|| {
                ArrowError::InvalidArgumentError(format!(
                    "table {}: column {} not set",
                    self.table.name, c.name
                ))
            })?);
        }
        RecordBatch::try_new(Arc::new(self.table.schema()), arrays)
    }
}

macro_rules! table {
    ($(#[$m:meta])* $modname:ident, $tname:literal, { $($(#[$cm:meta])* $c:ident : $k:ident = $n:literal),* $(,)? }) => {
        $(#[$m])*
        pub mod $modname {
            #[allow(unused_imports)]
            use super::{Col, TableDef, F64, F64OrNull, U32, U64, Utf8};
            $( $(#[$cm])* pub const $c: Col<$k> = Col::new($n); )*
            pub const TABLE: TableDef = TableDef {
                name: $tname,
                columns: &[$($c.def()),*],
            };
        }
    };
}

table!(
    /// One row per finished run: identity, configuration, packing and network summary, geometry
    /// hygiene. Written last: a run is done when its `runs` part exists.
    runs, "runs", {
        RUN_ID: Utf8 = "run_id",
        STUDY: Utf8 = "study",
        CONFIG_ID: U32 = "config_id",
        CONFIG_KEY: Utf8 = "config_key",
        /// The configuration key without the sample size (the σ–N axis).
        FAMILY: Utf8 = "family",
        SEED_INDEX: U64 = "seed_index",
        PACKING_SEED: U64 = "packing_seed",
        PSD: Utf8 = "psd",
        N_TARGET: Utf8 = "n_target",
        ASPECT: F64 = "aspect",
        POROSITY_TARGET: Utf8 = "porosity_target",
        WALL_THROAT: Utf8 = "wall_throat",
        WALLS: Utf8 = "walls",
        GAMMA: F64 = "gamma",
        TRAPPING: Utf8 = "trapping",
        SIDE: Utf8 = "side",
        CASCADE: Utf8 = "cascade",
        N_SPHERES: U64 = "n_spheres",
        N_PORES: U64 = "n_pores",
        N_THROATS: U64 = "n_throats",
        BOX_X: F64 = "box_x",
        BOX_Y: F64 = "box_y",
        BOX_Z: F64 = "box_z",
        POROSITY: F64 = "porosity",
        CORE_POROSITY: F64OrNull = "core_porosity",
        D_MEAN: F64 = "d_mean",
        D_MEAN_KIND: Utf8 = "d_mean_kind",
        COORDINATION: F64 = "coordination",
        MAX_OVERLAP: F64 = "max_overlap",
        /// Spheres with an empty power cell (no pore's vertex).
        N_HIDDEN: U64 = "n_hidden",
        /// Spheres crossing a wall plane (by ≤ 5 % of r; more is an input error).
        N_WALL_CROSSING: U64 = "n_wall_crossing",
        /// Largest wall crossing, as a fraction of the sphere's radius.
        MAX_WALL_CROSSING: F64 = "max_wall_crossing",
        /// Smallest pore void volume (m³) before sliver clamping: negative when a sliver pore
        /// was clamped to zero void (network::hygiene); other negative voids are an error.
        MIN_VOID_VOLUME: F64OrNull = "min_void_volume",
        VERSION: Utf8 = "version",
        SPEC_HASH: Utf8 = "spec_hash",
    }
);

table!(
    /// Saturation curve, one row per schedule step.
    curves, "curves", {
        RUN_ID: Utf8 = "run_id",
        STEP: U32 = "step",
        PC: F64 = "pc",
        PC_NORM: F64 = "pc_norm",
        SW: F64 = "sw",
        SW_WITH_SIDE: F64OrNull = "sw_with_side",
        DEPTH_NORM: F64 = "depth_norm",
        N_INVADED: U32 = "n_invaded",
        N_TRAPPED: U32 = "n_trapped",
    }
);

table!(
    /// Layer profiles along y, one row per (step, layer).
    layers, "layers", {
        RUN_ID: Utf8 = "run_id",
        STEP: U32 = "step",
        PC_NORM: F64 = "pc_norm",
        LAYER: U32 = "layer",
        Y_LO: F64 = "y_lo",
        Y_HI: F64 = "y_hi",
        Y_LO_NORM: F64 = "y_lo_norm",
        Y_HI_NORM: F64 = "y_hi_norm",
        POROSITY: F64OrNull = "porosity",
        SW: F64OrNull = "sw",
        N_PORES: U32 = "n_pores",
    }
);

table!(
    /// Subdomain statistics, one row per (step, subdomain).
    subdomains, "subdomains", {
        RUN_ID: Utf8 = "run_id",
        STEP: U32 = "step",
        PC_NORM: F64 = "pc_norm",
        CENTER_ID: U32 = "center_id",
        /// Size in D̄.
        SIZE: F64 = "size",
        SIZE_M: F64 = "size_m",
        CX: F64 = "cx",
        CY: F64 = "cy",
        CZ: F64 = "cz",
        /// Sphere centres inside (N_sub, thesis §5.3).
        N_SPHERES: U32 = "n_spheres",
        N_PORES: U32 = "n_pores",
        POROSITY: F64OrNull = "porosity",
        SW: F64OrNull = "sw",
    }
);

table!(
    /// Trapped W clusters, one row per cluster.
    clusters, "clusters", {
        RUN_ID: Utf8 = "run_id",
        CLUSTER_ID: U32 = "cluster_id",
        N_PORES: U32 = "n_pores",
        VOLUME: F64 = "volume",
        VOLUME_FRACTION: F64 = "volume_fraction",
        TRAPPED_AT: F64 = "trapped_at",
        TRAPPED_AT_NORM: F64 = "trapped_at_norm",
        CX: F64 = "cx",
        CY: F64 = "cy",
        CZ: F64 = "cz",
    }
);

table!(
    /// Per-pore table (opt-in, `[observe] pores = true`).
    pores, "pores", {
        RUN_ID: Utf8 = "run_id",
        PORE_ID: U32 = "pore_id",
        X: F64 = "x",
        Y: F64 = "y",
        Z: F64 = "z",
        VOLUME: F64 = "volume",
        CLASS: Utf8 = "class",
        LAYER: U32 = "layer",
        INVADED_AT: F64OrNull = "invaded_at",
        TRAPPED_AT: F64OrNull = "trapped_at",
    }
);

table!(
    /// Stage wall-clock times (s); the only table that differs between repeated runs.
    timings, "timings", {
        RUN_ID: Utf8 = "run_id",
        PACKING_S: F64 = "packing_s",
        NETWORK_S: F64 = "network_s",
        DRAINAGE_S: F64 = "drainage_s",
        /// Observables and, with `[mechanics]`, the coupled oedometer run.
        OBSERVE_S: F64 = "observe_s",
        THREADS: U32 = "threads",
    }
);

table!(
    /// Fluid force on every body (6 walls, then the spheres) at each `[observe] forces_at`
    /// p̄c (issue 12; thesis §3.3, eqs. 3.11–3.19): F = F^c + F^t* in N, p_n = 0.
    grain_forces, "grain_forces", {
        RUN_ID: Utf8 = "run_id",
        STEP: U32 = "step",
        PC_NORM: F64 = "pc_norm",
        BODY_ID: U32 = "body_id",
        /// "wall" or "sphere".
        KIND: Utf8 = "kind",
        X: F64 = "x",
        Y: F64 = "y",
        Z: F64 = "z",
        /// Sphere radius (0 for walls, whose position is the face centre).
        R: F64 = "r",
        FX: F64 = "fx",
        FY: F64 = "fy",
        FZ: F64 = "fz",
        /// Pressure part F^c (eq. 3.12).
        FCX: F64 = "fcx",
        FCY: F64 = "fcy",
        FCZ: F64 = "fcz",
        /// Interfacial part F^t* (eqs. 3.16–3.18).
        FTX: F64 = "ftx",
        FTY: F64 = "fty",
        FTZ: F64 = "ftz",
    }
);

table!(
    /// Per-step sums of the fluid forces (written with `grain_forces`): net vertical force on
    /// the bottom (y_min) and top (y_max) walls, Σ F_y and Σ |F| over the spheres (N).
    force_sums, "force_sums", {
        RUN_ID: Utf8 = "run_id",
        STEP: U32 = "step",
        PC: F64 = "pc",
        PC_NORM: F64 = "pc_norm",
        F_BOTTOM_Y: F64 = "f_bottom_y",
        F_TOP_Y: F64 = "f_top_y",
        SPHERES_FY: F64 = "spheres_fy",
        SPHERES_ABS_SUM: F64 = "spheres_abs_sum",
    }
);

table!(
    /// Coupled oedometer drainage (issue 14), one row per step: the mechanical curve.
    mech_curves, "mech_curves", {
        RUN_ID: Utf8 = "run_id",
        STEP: U32 = "step",
        PC: F64 = "pc",
        PC_NORM: F64 = "pc_norm",
        SW: F64 = "sw",
        /// ε11 = −Δh/h0, compression positive.
        EPS11: F64 = "eps11",
        /// Love–Weber contact stress over the reference box volume (Pa, tension positive).
        SIGMA_C_XX: F64 = "sigma_c_xx",
        SIGMA_C_YY: F64 = "sigma_c_yy",
        SIGMA_C_ZZ: F64 = "sigma_c_zz",
        SIGMA_C_XY: F64 = "sigma_c_xy",
        SIGMA_C_XZ: F64 = "sigma_c_xz",
        SIGMA_C_YZ: F64 = "sigma_c_yz",
        TOP_STRESS: F64 = "top_stress",
        CHI_MACRO: F64OrNull = "chi_macro",
        CHI_MICRO: F64OrNull = "chi_micro",
        CHI_MICRO_IDENTITY: F64OrNull = "chi_micro_identity",
        UNBALANCED: F64 = "unbalanced",
        ITERATIONS: U64 = "iterations",
        SEATED: U32 = "seated",
        UNSEATED: U32 = "unseated",
        SOLVER: Utf8 = "solver",
        /// Per run (repeated): oedometric modulus (Pa), reference top stress (Pa), porosity.
        E_OED: F64 = "e_oed",
        SIGMA0: F64 = "sigma0",
        POROSITY: F64 = "porosity",
    }
);

table!(
    /// Coupled oedometer drainage, one row per (step, layer): local χ (eqs. 6.8–6.9).
    mech_layers, "mech_layers", {
        RUN_ID: Utf8 = "run_id",
        STEP: U32 = "step",
        LAYER: U32 = "layer",
        Y_LO: F64 = "y_lo",
        Y_HI: F64 = "y_hi",
        SW: F64OrNull = "sw",
        PC: F64 = "pc",
        PC_LOCAL: F64OrNull = "pc_local",
        DSIG_C_YY: F64 = "dsig_c_yy",
        CHI_PC: F64OrNull = "chi_pc",
        CHI_PC_LOCAL: F64OrNull = "chi_pc_local",
    }
);

table!(
    /// Coupled oedometer drainage, one row per run: the consolidated state and its response.
    mech_runs, "mech_runs", {
        RUN_ID: Utf8 = "run_id",
        N_SPHERES: U64 = "n_spheres",
        /// Oedometric modulus measured by a small top-stress increment before drainage (Pa).
        E_OED: F64 = "e_oed",
        /// Top-wall stress of the consolidated state (Pa, compression positive).
        SIGMA0: F64 = "sigma0",
        /// Sample height h0 (m) and box volume V (m³) between the walls.
        H0: F64 = "h0",
        VOLUME: F64 = "volume",
        /// Box porosity of the DEM state (walls' box).
        POROSITY: F64 = "porosity",
        /// Coordination Z = 2C/N, mechanical Z_m, rattler fraction (YADE definitions,
        /// mechanics::dem::consolidate::coordination).
        Z: F64 = "z",
        Z_MECHANICAL: F64 = "z_mechanical",
        RATTLER_FRACTION: F64 = "rattler_fraction",
        SPHERE_CONTACTS: U64 = "sphere_contacts",
        WALL_CONTACTS: U64 = "wall_contacts",
        /// Contact law of the state: E (Pa), ks/kn, friction (degrees).
        YOUNG: F64 = "young",
        KS_KN: F64 = "ks_kn",
        FRICTION_DEG: F64 = "friction_deg",
        SOLVER: Utf8 = "solver",
        /// Steps whose equilibrium fell back or left loads unseated (quasi-static), or did not
        /// reach the tolerance (explicit).
        STEPS_UNSEATED: U32 = "steps_unseated",
    }
);

table!(
    /// Pendular bridges (issue 15; thesis ch. 7), one row per (model, step): the bridge life
    /// cycle on the run's drainage (`pendular::cycle`).
    bridges, "bridges", {
        RUN_ID: Utf8 = "run_id",
        /// "fun", "pen" or "fun+pen" (research/pendular.md §4).
        MODEL: Utf8 = "model",
        STEP: U32 = "step",
        PC: F64 = "pc",
        PC_NORM: F64 = "pc_norm",
        N_BRIDGES: U32 = "n_bridges",
        FORMED: U32 = "formed",
        RUPTURED: U32 = "ruptured",
        /// N̄_m = 2·N_bridges/N_spheres.
        MENISCI_PER_PARTICLE: F64 = "menisci_per_particle",
        /// Σ V_b (m³).
        VOLUME: F64 = "volume",
        /// s_fun with side pores unless closed (`curves.sw_with_side`; thesis Listing 7.1).
        SW_FUNICULAR: F64 = "sw_funicular",
        SW_PENDULAR: F64 = "sw_pendular",
        /// s_w = s_fun + s_pen (Pen: s_pen).
        SW_TOTAL: F64 = "sw_total",
        MEAN_FORCE: F64 = "mean_force",
        /// σ^pen (eq. 7.8) over the box volume, Pa, > 0 for attraction.
        SIGMA_PEN_XX: F64 = "sigma_pen_xx",
        SIGMA_PEN_YY: F64 = "sigma_pen_yy",
        SIGMA_PEN_ZZ: F64 = "sigma_pen_zz",
    }
);

table!(
    /// Coupled oedometer drainage split by the source of the capillary forces (issue 14
    /// Deliver 2's fluid-stress tensor; issue 15 Deliver 4), one row per (model, step): with
    /// `[mechanics]` always model "fun" (the `mech_curves` run), and every `[pendular]` model.
    capillary_stress, "capillary_stress", {
        RUN_ID: Utf8 = "run_id",
        MODEL: Utf8 = "model",
        STEP: U32 = "step",
        PC: F64 = "pc",
        PC_NORM: F64 = "pc_norm",
        /// Total W saturation of the model (s_fun + s_pen), side pores counted unless closed
        /// (thesis Listing 7.1, as `bridges.sw_total`; `mech_curves.sw` counts interior pores).
        SW: F64 = "sw",
        EPS11: F64 = "eps11",
        /// Δσ^c (Love–Weber contact stress change from the reference, Pa, tension positive).
        DSIG_C_XX: F64 = "dsig_c_xx",
        DSIG_C_YY: F64 = "dsig_c_yy",
        DSIG_C_ZZ: F64 = "dsig_c_zz",
        /// σ^fun = −(1/V)(Σ_p x_p ⊗ F_p + Σ_w x_w ⊗ F_w) of the funicular fluid forces
        /// (research/dem.md §12.5, D13; Pa, = pc at saturation up to boundary effects).
        SIGMA_FUN_XX: F64 = "sigma_fun_xx",
        SIGMA_FUN_YY: F64 = "sigma_fun_yy",
        SIGMA_FUN_ZZ: F64 = "sigma_fun_zz",
        SIGMA_FUN_XY: F64 = "sigma_fun_xy",
        SIGMA_FUN_XZ: F64 = "sigma_fun_xz",
        SIGMA_FUN_YZ: F64 = "sigma_fun_yz",
        /// σ^pen (eq. 7.8, Pa).
        SIGMA_PEN_XX: F64 = "sigma_pen_xx",
        SIGMA_PEN_YY: F64 = "sigma_pen_yy",
        SIGMA_PEN_ZZ: F64 = "sigma_pen_zz",
        CHI_MACRO: F64OrNull = "chi_macro",
        CHI_MICRO: F64OrNull = "chi_micro",
        UNBALANCED: F64 = "unbalanced",
        N_BRIDGES: U32 = "n_bridges",
    }
);

/// Tables of the coupled oedometer run (`[mechanics]` studies; `porestudy oedometer --parquet`
/// writes the first two).
pub const MECHANICS: [&TableDef; 3] = [&mech_curves::TABLE, &mech_layers::TABLE, &mech_runs::TABLE];

/// Every table the runner writes.
pub const ALL: [&TableDef; 14] = [
    &bridges::TABLE,
    &capillary_stress::TABLE,
    &mech_curves::TABLE,
    &mech_layers::TABLE,
    &mech_runs::TABLE,
    &runs::TABLE,
    &curves::TABLE,
    &layers::TABLE,
    &subdomains::TABLE,
    &clusters::TABLE,
    &pores::TABLE,
    &timings::TABLE,
    &grain_forces::TABLE,
    &force_sums::TABLE,
];

/// The definition of a table by folder name.
pub fn table(name: &str) -> Option<&'static TableDef> {
    ALL.iter().copied().find(|t| t.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_every_table_starts_with_run_id() {
        for t in ALL {
            assert_eq!(t.columns[0].name, "run_id", "{}", t.name);
            for (i, c) in t.columns.iter().enumerate() {
                assert!(
                    t.columns[..i].iter().all(|d| d.name != c.name),
                    "{}.{} twice",
                    t.name,
                    c.name
                );
            }
            // Table names are unique, and `table` finds each definition by its name (compared
            // by content: references to a `const` need not be the same address).
            assert_eq!(
                ALL.iter().filter(|u| u.name == t.name).count(),
                1,
                "{}",
                t.name
            );
            let found = table(t.name).unwrap();
            assert!(found.columns == t.columns, "{}", t.name);
        }
    }

    #[test]
    fn batch_checks_columns_types_and_lengths() {
        let ok = Batch::new(&timings::TABLE)
            .set(timings::THREADS, vec![2])
            .set_str(timings::RUN_ID, "r", 1)
            .set(timings::PACKING_S, vec![0.1])
            .set(timings::NETWORK_S, vec![0.2])
            .set(timings::DRAINAGE_S, vec![0.3])
            .set(timings::OBSERVE_S, vec![0.4])
            .finish()
            .unwrap();
        assert_eq!(ok.schema().as_ref(), &timings::TABLE.schema());
        let missing = Batch::new(&timings::TABLE)
            .set_str(timings::RUN_ID, "r", 1)
            .finish()
            .unwrap_err()
            .to_string();
        assert!(missing.contains("column packing_s not set"), "{missing}");
        let foreign = Batch::new(&timings::TABLE)
            .set(curves::SW, vec![0.5])
            .finish()
            .unwrap_err()
            .to_string();
        assert!(
            foreign.contains("column sw is not part of the table"),
            "{foreign}"
        );
        let rows = Batch::new(&timings::TABLE)
            .set_str(timings::RUN_ID, "r", 1)
            .set(timings::PACKING_S, vec![0.1, 0.2])
            .finish()
            .unwrap_err()
            .to_string();
        assert!(rows.contains("2 rows, expected 1"), "{rows}");
        let nan = Batch::new(&timings::TABLE)
            .set(timings::PACKING_S, vec![f64::NAN])
            .finish()
            .unwrap_err()
            .to_string();
        assert!(nan.contains("not finite"), "{nan}");
    }
}
