//! `[pendular]` studies (issue 15): every run evaluates the listed bridge models on its drainage
//! (`bridges` table) and, with `[mechanics]`, drains its DEM state with the bridge forces added
//! to the fluid forces (`capillary_stress` table). Checked on YADE's consolidated 1000-sphere
//! state, with- and without-trap: bad `[pendular]` values are named (file, key, value); the
//! saturations add up (s_w = s_fun + s_pen; Fun has no pendular water, Pen no funicular, Fun's
//! s_fun is the drainage curve with side pores); without trapping Pen holds at least Fun+Pen's bridges at every
//! step (same pc and rupture rule on a superset of pairs); with trapping the total water never
//! increases; the "fun" rows are the `mech_curves` run bit for bit, and Fun+Pen equals Fun bit
//! for bit at every step before its first bridge; σ^fun of the saturated steps is the imposed
//! pc (research/dem.md §12.5) within the boundary deficit; 1 vs 2 threads are bit-identical.
mod common;
use arrow_array::{Array, Float64Array, StringArray, UInt32Array};
use common::{contents, yade_oedometer_state};
use porestudy::runner;
use porestudy::store;
use porestudy::study::Study;
use std::collections::BTreeMap;
use std::path::Path;

fn parse(text: &str, dir: &Path) -> Result<Study, String> {
    Study::parse(text, "pen.toml", dir).map_err(|e| e.to_string())
}

/// Columns of one part file by model: model → column values.
fn by_model(path: &Path, name: &str) -> BTreeMap<String, Vec<f64>> {
    let b = &store::read_parquet(path).unwrap()[0];
    let m = b.column_by_name("model").unwrap();
    let m = m.as_any().downcast_ref::<StringArray>().unwrap();
    let a = b.column_by_name(name).unwrap();
    let mut out: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for i in 0..a.len() {
        let v = if let Some(f) = a.as_any().downcast_ref::<Float64Array>() {
            if f.is_null(i) {
                f64::NAN
            } else {
                f.value(i)
            }
        } else {
            a.as_any().downcast_ref::<UInt32Array>().unwrap().value(i) as f64
        };
        out.entry(m.value(i).to_string()).or_default().push(v);
    }
    out
}

fn col(path: &Path, name: &str) -> Vec<f64> {
    let b = &store::read_parquet(path).unwrap()[0];
    let a = b.column_by_name(name).unwrap();
    let a = a.as_any().downcast_ref::<Float64Array>().unwrap();
    (0..a.len())
        .map(|i| if a.is_null(i) { f64::NAN } else { a.value(i) })
        .collect()
}

#[test]
fn pendular_section_is_validated() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let base = "name = \"p\"\nseeds = 1\n[packing]\nn = 200\nporosity = \"densest\"\n[pendular]\n";
    let e = parse(&format!("{base}theta_deg = 75\n"), dir).unwrap_err();
    assert!(
        e.contains("pen.toml:7") && e.contains("pendular.theta_deg") && e.contains("75"),
        "{e}"
    );
    let e = parse(&format!("{base}models = [\"fun\", \"funicular\"]\n"), dir).unwrap_err();
    assert!(e.contains("funicular"), "{e}");
    let e = parse(&format!("{base}models = [\"pen\", \"pen\"]\n"), dir).unwrap_err();
    assert!(e.contains("pendular.models") && e.contains("twice"), "{e}");
    let e = parse(&format!("{base}creation = \"far\"\n"), dir).unwrap_err();
    assert!(e.contains("far"), "{e}");
    // Drainage-only pendular studies need no DEM state.
    let s = parse(&format!("{base}models = [\"pen\", \"fun+pen\"]\n"), dir).unwrap();
    let p = s.file.pendular.unwrap();
    assert_eq!(p.models.0.len(), 2);
    assert_eq!(p.theta_deg, 0.0);
}

#[test]
fn bridge_models_on_the_yade_state() {
    let input = tempfile::tempdir().unwrap();
    let st = yade_oedometer_state();
    porestudy::mechanics::dem::io::write(&st, &input.path().join("yade1000.state")).unwrap();
    let text = "name = \"pst\"\n[packing]\nfiles = [\"*.state\"]\n[network]\nwalls = \"sphere-bounds\"\ngamma = 10.0\n[drainage]\ntrapping = [\"with\", \"without\"]\nschedule = { pc_norm_max = 16, steps = 40 }\n[observe]\nlayers = 0\n[mechanics]\nlayers = 5\nsolver = \"quasi-static\"\n[pendular]\nmodels = [\"fun\", \"pen\", \"fun+pen\"]\n";
    let s = parse(text, input.path()).unwrap();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    runner::run_study(&s, &common::run_options(a.path(), 2)).unwrap();
    runner::run_study(&s, &common::run_options(b.path(), 1)).unwrap();
    let ds = a.path().join("pst");
    let ca = contents(&ds);
    assert_eq!(ca, contents(&b.path().join("pst")), "1 vs 2 threads");
    for run in porestudy::study::expand::runs(&s).unwrap() {
        let trap = run.config.trapping == porestudy::drainage::Trapping::With;
        let part = |t: &str| ds.join(t).join(format!("part-{}.parquet", run.run_id));
        let br = part("bridges");
        let (n_b, sw_f, sw_p, sw_t, vol) = (
            by_model(&br, "n_bridges"),
            by_model(&br, "sw_funicular"),
            by_model(&br, "sw_pendular"),
            by_model(&br, "sw_total"),
            by_model(&br, "volume"),
        );
        assert_eq!(
            n_b.keys().collect::<Vec<_>>(),
            ["fun", "fun+pen", "pen"],
            "models"
        );
        // Side pores counted (open side), as the thesis listing's getSaturation(True).
        let sw_curve = col(&part("curves"), "sw_with_side");
        for (k, (a, b)) in sw_f["fun"].iter().zip(&sw_curve).enumerate() {
            assert!((a - b).abs() < 1e-12, "step {k}: s_fun {a} vs curve {b}");
        }
        assert_eq!(by_model(&part("capillary_stress"), "sw")["fun"], sw_curve);
        assert!(n_b["fun"].iter().all(|&n| n == 0.0));
        assert!(
            sw_f["pen"].iter().all(|&s| s == 0.0),
            "Pen has no funicular water"
        );
        for m in ["fun", "pen", "fun+pen"] {
            for k in 0..sw_t[m].len() {
                assert!((sw_t[m][k] - sw_f[m][k] - sw_p[m][k]).abs() < 1e-12);
            }
        }
        let last = sw_t["fun+pen"].len() - 1;
        assert_eq!(n_b["fun+pen"][0], 0.0, "no bridge while saturated");
        assert!(n_b["fun+pen"][last] > 100.0, "bridges after drainage");
        // Pendular water at the end: a few percent (thesis §7.4: 0.03–0.05 of the pores at
        // 40,000 spheres); with trapping below the trapped funicular water, without it the
        // main part (thesis: the funicular water drains away).
        let (pend, fun) = (sw_p["fun+pen"][last], sw_f["fun+pen"][last]);
        eprintln!("trap {trap}: end s_pen {pend}, s_fun {fun}");
        assert!((0.003..0.1).contains(&pend), "pendular water {pend}");
        assert!(
            if trap { pend < fun } else { pend > fun },
            "s_pen {pend} vs s_fun {fun}"
        );
        if trap {
            // Total W volume (funicular + pendular) never increases.
            assert!(vol["fun+pen"][last] > 0.0);
            for k in 1..=last {
                let (w0, w1) = (sw_t["fun+pen"][k - 1], sw_t["fun+pen"][k]);
                assert!(w1 <= w0 + 1e-12, "step {k}: {w0} → {w1}");
            }
        } else {
            for (k, (p, fp)) in n_b["pen"].iter().zip(&n_b["fun+pen"]).enumerate() {
                assert!(p >= fp, "step {k}: Pen {p} < Fun+Pen {fp}");
            }
        }
        // capillary_stress: "fun" is the mech_curves run; Fun+Pen = Fun before its first bridge.
        let cs = part("capillary_stress");
        let eps = by_model(&cs, "eps11");
        let chi = by_model(&cs, "chi_micro");
        let nb_cs = by_model(&cs, "n_bridges");
        let eps_mc = col(&part("mech_curves"), "eps11");
        assert_eq!(eps["fun"].len(), eps_mc.len());
        for k in 0..eps_mc.len() {
            assert_eq!(eps["fun"][k].to_bits(), eps_mc[k].to_bits(), "step {k}");
        }
        assert_eq!(nb_cs["fun+pen"], n_b["fun+pen"]);
        let first = n_b["fun+pen"].iter().position(|&n| n > 0.0).unwrap();
        assert!(first > 1);
        for k in 0..first {
            assert_eq!(eps["fun+pen"][k].to_bits(), eps["fun"][k].to_bits());
            assert!(
                chi["fun+pen"][k].to_bits() == chi["fun"][k].to_bits() || chi["fun"][k].is_nan()
            );
        }
        // Bridges pull the grains together: more compression at the end than Fun.
        assert!(
            eps["fun+pen"][last] > eps["fun"][last],
            "ε11 fun+pen {} vs fun {}",
            eps["fun+pen"][last],
            eps["fun"][last]
        );
        // σ^fun of a saturated step: the imposed suction (research/dem.md §12.5), short of it
        // by the boundary pores' share (the saturated χ of this state is ≈ 0.9).
        let (sf, pc) = (by_model(&cs, "sigma_fun_yy"), by_model(&cs, "pc"));
        let ratio = sf["fun"][1] / pc["fun"][1];
        assert!((0.8..1.05).contains(&ratio), "σ^fun/pc saturated {ratio}");
        assert!(by_model(&cs, "sigma_fun_yy")["pen"]
            .iter()
            .all(|&x| x == 0.0));
        let sp = by_model(&cs, "sigma_pen_yy");
        let dc = by_model(&cs, "dsig_c_yy");
        for m in ["fun", "fun+pen", "pen"] {
            eprintln!(
                "trap {trap} {m}: σfun/pc(1) {:.4}; end: −Δσc_yy {:.4e}, σfun {:.4e}, σpen {:.4e}, pc {:.4e}",
                sf[m][1] / pc[m][1],
                -dc[m][last],
                sf[m][last],
                sp[m][last],
                pc[m][last]
            );
        }
        assert!(sp["pen"][1] > 0.0 && sp["fun+pen"][last] > 0.0);
        // Bridge forces are internal pair forces: the contact stress they cause is σ^pen
        // (first-moment identity, research/dem.md §11.3, with no wall term), and the response
        // is linear, so Fun+Pen − Fun is Fun+Pen's σ^pen. Tolerances: loads seated on
        // neighbours (rattlers) carry a small part through seat contacts (1e-3), and which
        // spheres are seated depends on the load, so the sum is not exactly linear (measured
        // 1.7e-3 at step 20 with trapping; 5e-3).
        for k in [last / 2, last] {
            let pen_only = -dc["pen"][k];
            assert!(
                (pen_only - sp["pen"][k]).abs() <= 1e-3 * sp["pen"][k],
                "step {k}"
            );
            let added = dc["fun"][k] - dc["fun+pen"][k];
            let want = sp["fun+pen"][k];
            assert!(
                (added - want).abs() <= 5e-3 * want.max(1e-9),
                "step {k}: {added} vs {want}"
            );
        }
        // Thesis §7.4 (figs. 7.11–7.12): with trapping σ^fun > σ^pen at the end; without,
        // the bridges dominate.
        if trap {
            assert!(sf["fun+pen"][last] > sp["fun+pen"][last]);
        } else {
            assert!(sp["fun+pen"][last] > sf["fun+pen"][last]);
        }
    }
    // Resume: nothing left to do, nothing rewritten.
    runner::run_study(&s, &common::run_options(a.path(), 1)).unwrap();
    assert_eq!(contents(&ds), ca, "resume rewrote a finished dataset");
}

/// The bridge part of the strain, ε11(Fun+Pen) − ε11(Fun), with the explicit solver (bridge
/// forces at the current gaps, `pendular::bank`) and the quasi-static one (reference gaps) on a
/// dense REFD state (400 spheres, with trapping), where both solvers see the elastic response
/// (on YADE's loose 1000-sphere state they do not: slip makes the explicit run swell, see
/// tests/oedometer_yade.rs). The bridge counts come from the drainage alone and agree exactly.
/// Measured at the commit of this test: bridge part 2.90e-6 (explicit) vs 2.44e-6 (quasi-static),
/// Fun 6.46e-6 vs 7.30e-6; the 25 % bound was set before this run (on the loose state the
/// explicit bridge part was 4.8e-7 against 2.9e-7).
#[test]
fn explicit_and_quasi_static_agree_on_the_bridge_strain() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let study = |solver: &str| {
        format!("name = \"px\"\nseeds = 1\n[packing]\nn = 400\nporosity = {{ consolidate = \"refd\" }}\n[drainage]\ntrapping = \"with\"\nschedule = {{ pc_norm_max = 16, steps = 16 }}\n[observe]\nlayers = 0\n[mechanics]\nlayers = 2\nsolver = \"{solver}\"\n[pendular]\nmodels = \"fun+pen\"\n")
    };
    let mut share = Vec::new();
    for solver in ["explicit", "quasi-static"] {
        let s = parse(&study(solver), dir).unwrap();
        let out = tempfile::tempdir().unwrap();
        runner::run_study(&s, &common::run_options(out.path(), 2)).unwrap();
        let run = &porestudy::study::expand::runs(&s).unwrap()[0];
        let cs = out
            .path()
            .join("px/capillary_stress")
            .join(format!("part-{}.parquet", run.run_id));
        let (eps, nb) = (by_model(&cs, "eps11"), by_model(&cs, "n_bridges"));
        let last = eps["fun"].len() - 1;
        assert!(nb["fun+pen"][last] > 30.0);
        let d = eps["fun+pen"][last] - eps["fun"][last];
        eprintln!(
            "{solver}: ε11 fun {:.4e}, fun+pen {:.4e}, bridge part {d:.4e}, bridges {}",
            eps["fun"][last], eps["fun+pen"][last], nb["fun+pen"][last]
        );
        share.push((d, nb["fun+pen"].clone()));
    }
    assert_eq!(
        share[0].1, share[1].1,
        "bridge counts come from the drainage"
    );
    let (ex, qs) = (share[0].0, share[1].0);
    assert!(ex > 0.0 && qs > 0.0);
    assert!(
        (ex - qs).abs() <= 0.25 * qs,
        "explicit {ex:.4e} vs quasi-static {qs:.4e}"
    );
}
