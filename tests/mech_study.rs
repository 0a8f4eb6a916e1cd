//! `[mechanics]` studies (issue 14): every run drains its DEM state under oedometer conditions
//! and writes `mech_curves`, `mech_layers` and `mech_runs` beside the drainage tables.
//! Checked: the study is rejected without DEM states and with bad `[mechanics]` values (file,
//! key, value named); the runner's tables equal a direct library run on the same state and
//! network; χ^m from the contact forces equals the first-moment identity of the fluid forces
//! (dem.md §11.3) to 1e-6 at every quasi-static step; mech_curves.sw is the drainage curve;
//! 1 vs 2 threads give bit-identical datasets; a finished dataset resumes with nothing to do.
mod common;
use arrow_array::{Array, Float64Array, StringArray, UInt64Array};
use common::{contents, yade_oedometer_state};
use porestudy::runner;
use porestudy::store;
use porestudy::study::Study;
use std::path::Path;

fn opts(out: &Path, jobs: usize) -> porestudy::runner::RunOptions {
    common::run_options(out, jobs)
}

fn col(path: &Path, name: &str) -> Vec<f64> {
    let b = &store::read_parquet(path).unwrap()[0];
    let a = b.column_by_name(name).unwrap();
    let a = a.as_any().downcast_ref::<Float64Array>().unwrap();
    (0..a.len())
        .map(|i| if a.is_null(i) { f64::NAN } else { a.value(i) })
        .collect()
}

fn parse(text: &str, dir: &Path) -> Result<Study, String> {
    Study::parse(text, "mech.toml", dir).map_err(|e| e.to_string())
}

#[test]
fn mechanics_needs_dem_states_and_valid_values() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let e = parse(
        "name = \"m\"\nseeds = 1\n[packing]\nn = 200\nporosity = \"densest\"\n[mechanics]\n",
        dir,
    )
    .unwrap_err();
    assert!(
        e.contains("mech.toml") && e.contains("packing.porosity") && e.contains("DEM states"),
        "{e}"
    );
    let e = parse(
        "name = \"m\"\nseeds = 1\n[packing]\nn = 200\nporosity = { consolidate = \"fixed\" }\n[mechanics]\nyoung = -1\n",
        dir,
    )
    .unwrap_err();
    assert!(
        e.contains("mech.toml:7") && e.contains("mechanics.young") && e.contains("-1"),
        "{e}"
    );
    let e = parse(
        "name = \"m\"\nseeds = 1\n[packing]\nn = 200\nporosity = { consolidate = \"fixed\" }\n[mechanics]\nsolver = \"implicit\"\n",
        dir,
    )
    .unwrap_err();
    assert!(e.contains("implicit"), "{e}");
    // A valid section parses, with the defaults of the library.
    let s = parse(
        "name = \"m\"\nseeds = 1\n[packing]\nn = 200\nporosity = { consolidate = \"fixed\" }\n[mechanics]\nlayers = 4\n",
        dir,
    )
    .unwrap();
    let m = s.file.mechanics.unwrap();
    assert_eq!((m.layers, m.young, m.ks_kn), (4, 15e7, 0.4));
}

/// YADE's consolidated 1000-sphere state as a `.state` file study input, with- and
/// without-trap: the runner's mech tables against a direct library run.
#[test]
fn state_file_study_equals_the_library_run() {
    use porestudy::drainage;
    use porestudy::mechanics::{local_chi, oedometer};
    let input = tempfile::tempdir().unwrap();
    let st = yade_oedometer_state();
    porestudy::mechanics::dem::io::write(&st, &input.path().join("yade1000.state")).unwrap();
    let text = "name = \"mst\"\n[packing]\nfiles = [\"*.state\"]\n[network]\nwalls = \"sphere-bounds\"\ngamma = 10.0\n[drainage]\ntrapping = [\"with\", \"without\"]\nschedule = { pc_norm_max = 16, steps = 40 }\n[observe]\nlayers = 0\n[mechanics]\nlayers = 5\nsolver = \"quasi-static\"\n";
    let s = parse(text, input.path()).unwrap();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    runner::run_study(&s, &opts(a.path(), 1)).unwrap();
    runner::run_study(&s, &opts(b.path(), 2)).unwrap();
    let ds = a.path().join("mst");
    let (ca, cb) = (contents(&ds), contents(&b.path().join("mst")));
    for t in ["mech_curves", "mech_layers", "mech_runs"] {
        assert_eq!(
            ca.keys()
                .filter(|k| k.starts_with(&format!("{t}/")))
                .count(),
            2,
            "{t}: one part per run"
        );
    }
    assert_eq!(ca, cb, "1 vs 2 threads");
    // Resume: nothing left to do, nothing rewritten.
    runner::run_study(&s, &opts(a.path(), 1)).unwrap();
    assert_eq!(contents(&ds), ca, "resume rewrote a finished dataset");

    // The library, directly: same packing, network options, drainage and mechanics defaults.
    let p = oedometer::packing_of(&st);
    let runs = porestudy::study::expand::runs(&s).unwrap();
    for run in &runs {
        let net = {
            let mut n = porestudy::network::build(
                &p,
                &porestudy::runner::pipeline::network_options(&run.config),
            )
            .unwrap();
            porestudy::network::check_built(&p, &mut n).unwrap();
            n
        };
        let spec = porestudy::runner::pipeline::drainage_spec(
            &run.config,
            &s.file.drainage.schedule,
            p.mean_diameter(),
        );
        let ev = drainage::solve(&net, &spec).unwrap();
        let opts =
            porestudy::runner::mech_tables::oedometer_options(s.file.mechanics.as_ref().unwrap());
        let r = oedometer::run(&st, &net, &ev, &opts).unwrap();
        let lc = local_chi::local_chi(&net, &ev, &r).unwrap();
        let part = |t: &str| ds.join(t).join(format!("part-{}.parquet", run.run_id));
        let mc = part("mech_curves");
        let chi_m = col(&mc, "chi_micro");
        let chi_id = col(&mc, "chi_micro_identity");
        let eps = col(&mc, "eps11");
        assert_eq!(chi_m.len(), r.steps.len());
        for (k, m) in r.steps.iter().enumerate() {
            assert_eq!(eps[k].to_bits(), m.eps11.to_bits(), "step {k} ε11");
            if m.chi_micro.is_finite() {
                assert_eq!(chi_m[k].to_bits(), m.chi_micro.to_bits(), "step {k} χ^m");
                // dem.md §11.3: contact-stress change = first moment of the applied forces.
                assert!(
                    (chi_m[k] - chi_id[k]).abs() <= 1e-6 * chi_id[k].abs().max(1e-3),
                    "step {k}: χ^m {} vs identity {}",
                    chi_m[k],
                    chi_id[k]
                );
            }
        }
        let ml = part("mech_layers");
        let chi_l = col(&ml, "chi_pc_local");
        assert_eq!(chi_l.len(), lc.chi_pc_local.len());
        assert_eq!(chi_l.len(), r.steps.len() * 5);
        // mech_curves.sw is the drainage curve of the same run.
        let sw_m = col(&mc, "sw");
        let sw_c = col(&part("curves"), "sw");
        assert_eq!(sw_m, sw_c);
        // The saturated loading (thesis §6.2): χ^m ≈ 0.9 for this state (YADE 0.86–0.96).
        assert!((0.8..1.0).contains(&chi_m[1]), "saturated χ^m {}", chi_m[1]);
        // mech_runs: the state and its response.
        let mr = part("mech_runs");
        assert_eq!(col(&mr, "e_oed")[0].to_bits(), r.e_oed.to_bits());
        assert!((0.42..0.45).contains(&col(&mr, "porosity")[0]));
        let b = &store::read_parquet(&mr).unwrap()[0];
        let solver = b.column_by_name("solver").unwrap();
        let solver = solver.as_any().downcast_ref::<StringArray>().unwrap();
        assert_eq!(solver.value(0), "quasi-static");
        let n = b.column_by_name("n_spheres").unwrap();
        let n = n.as_any().downcast_ref::<UInt64Array>().unwrap();
        assert_eq!(n.value(0), 1000);
        // YADE's thesis-script state: Z = 3.83 (BENCHMARKS.md "Consolidation").
        let z = col(&mr, "z")[0];
        assert!((3.5..4.2).contains(&z), "Z {z}");
    }
}

/// Generated consolidated packings: the runner consolidates, then drains mechanically.
#[test]
fn consolidated_study_writes_mech_tables() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = parse(
        "name = \"mc\"\nseeds = 2\n[packing]\nbox_mm = [4.0, 4.5, 4.0]\nporosity = { consolidate = \"fixed\" }\n[drainage]\nschedule = { pc_norm_max = 20, steps = 30 }\n[mechanics]\nsolver = \"quasi-static\"\n",
        dir,
    )
    .unwrap();
    let a = tempfile::tempdir().unwrap();
    runner::run_study(&s, &opts(a.path(), 2)).unwrap();
    let ds = a.path().join("mc");
    for seed in 0..2 {
        let mr = ds
            .join("mech_runs")
            .join(format!("part-c000-s{seed:04}.parquet"));
        let runs = ds
            .join("runs")
            .join(format!("part-c000-s{seed:04}.parquet"));
        // The same spheres and box: the DEM state's porosity is the runs table's.
        let (pm, pr) = (col(&mr, "porosity")[0], col(&runs, "porosity")[0]);
        assert!((pm - pr).abs() < 1e-12, "porosity {pm} vs {pr}");
        let e = col(&mr, "e_oed")[0];
        let s0 = col(&mr, "sigma0")[0];
        // 100 kPa confinement of E = 150 MPa glass beads: E_oed of the order of 10–60 MPa.
        assert!((5e6..1e8).contains(&e), "E_oed {e}");
        // σ0 in the state's sign (tension positive): the 100 kPa confinement.
        assert!((0.9e5..1.1e5).contains(&-s0), "σ0 {s0}");
        let mc = ds
            .join("mech_curves")
            .join(format!("part-c000-s{seed:04}.parquet"));
        let (chi_m, chi_id) = (col(&mc, "chi_micro"), col(&mc, "chi_micro_identity"));
        for k in 1..chi_m.len() {
            assert!(
                (chi_m[k] - chi_id[k]).abs() <= 1e-6 * chi_id[k].abs().max(1e-3),
                "seed {seed} step {k}: {} vs {}",
                chi_m[k],
                chi_id[k]
            );
        }
    }
}

/// The `bishop` analysis stage against a brute-force recomputation from the mech_curves parts,
/// and the report's mechanics section and figures.
#[cfg(feature = "analysis")]
#[test]
fn bishop_stage_and_report_of_a_mechanics_dataset() {
    use porestudy::analysis::mech;
    let input = tempfile::tempdir().unwrap();
    let st = yade_oedometer_state();
    // Any extension: state files are recognised by their first line.
    porestudy::mechanics::dem::io::write(&st, &input.path().join("a.dem")).unwrap();
    std::fs::create_dir_all(input.path().join("references")).unwrap();
    std::fs::write(
        input.path().join("references/msa.toml"),
        "[[mechanics]]\nquantity = \"saturated_gap\"\nvalue = 0.5\norigin = \"ours-before-data\"\ntext = \"within 50 %\"\ncondition = \"test\"\nsource = \"issue 14\"\n\n[[mechanics]]\nquantity = \"saturated_chi\"\nvalue = 1.0\ndirection = \"above\"\norigin = \"thesis\"\ntext = \"≥ 1\"\ncondition = \"test\"\nsource = \"§6.2\"\n",
    )
    .unwrap();
    let text = "name = \"msa\"\n[packing]\nfiles = [\"*.dem\"]\n[network]\nwalls = \"sphere-bounds\"\ngamma = 10.0\n[drainage]\nschedule = { pc_norm_max = 16, steps = 40 }\n[mechanics]\nlayers = 4\nsolver = \"quasi-static\"\n";
    let s = parse(text, input.path()).unwrap();
    let out = tempfile::tempdir().unwrap();
    runner::run_study(&s, &opts(out.path(), 2)).unwrap();
    let ds = out.path().join("msa");
    let m = mech::mechanics(&ds).unwrap();
    assert_eq!(m.len(), 1);
    let c = &m[0];
    assert_eq!((c.n_runs, c.n), (1, 1000.0));
    // Brute force from the part file: saturated steps and one s_w bin.
    let part = ds.join("mech_curves").join("part-c000-s0000.parquet");
    let (sw, pcn, chi_m, chi_mu) = (
        col(&part, "sw"),
        col(&part, "pc_norm"),
        col(&part, "chi_macro"),
        col(&part, "chi_micro"),
    );
    let sat: Vec<usize> = (0..sw.len())
        .filter(|&k| pcn[k] > 0.0 && sw[k] >= mech::SATURATED)
        .collect();
    assert!(sat.len() >= 3, "saturated steps {}", sat.len());
    let mean = |v: &[f64], ks: &[usize]| ks.iter().map(|&k| v[k]).sum::<f64>() / ks.len() as f64;
    assert!((c.sat_chi_micro.mean - mean(&chi_mu, &sat)).abs() < 1e-12);
    assert!((c.sat_chi_macro.mean - mean(&chi_m, &sat)).abs() < 1e-12);
    for b in &c.bins {
        let ks: Vec<usize> = (0..sw.len())
            .filter(|&k| pcn[k] > 0.0 && sw[k] >= b.sw_lo && (sw[k] < b.sw_hi || b.sw_hi >= 1.0))
            .collect();
        assert!(!ks.is_empty());
        assert!(
            (b.chi_micro.mean - mean(&chi_mu, &ks)).abs() < 1e-12,
            "bin {}",
            b.sw_lo
        );
        assert!((b.sw.mean - mean(&sw, &ks)).abs() < 1e-12);
        // One run: no interval.
        assert!(b.chi_micro.ci95.is_nan());
    }
    // Saturated χ^m falls short of Terzaghi's 1 by the fluid-load budget (issue 25; the
    // `load_*` columns of mech_curves): the lever of the suction entering at the top, the
    // lateral walls' vertical fluid force and the rattlers' loads, to 0.005 at every saturated
    // step (tests/chi_windows.rs derives the split).
    let (lever, lateral, rattlers) = (
        col(&part, "load_lever"),
        col(&part, "load_lateral"),
        col(&part, "load_rattlers"),
    );
    for &k in &sat {
        let parts = lever[k] + lateral[k] + rattlers[k];
        assert!(
            (1.0 - chi_mu[k] - parts).abs() < 0.005,
            "step {k}: 1 − χ^m {} vs budget {parts}",
            1.0 - chi_mu[k]
        );
    }
    assert!(!c.local.is_empty());
    // The report: mechanics section, claim verdicts, figures on disk.
    let reports = tempfile::tempdir().unwrap();
    let md = porestudy::report::build(&s, &ds, reports.path()).unwrap();
    let md = std::fs::read_to_string(md).unwrap();
    assert!(
        md.contains("## Mechanics: oedometer drainage and Bishop's χ"),
        "{md}"
    );
    let line = |q: &str| {
        md.lines()
            .find(|l| l.starts_with(&format!("| {q} |")))
            .unwrap()
            .to_string()
    };
    assert!(
        line("SaturatedGap").ends_with("| hit |"),
        "{}",
        line("SaturatedGap")
    );
    assert!(
        line("SaturatedChi").ends_with("| **miss** |"),
        "{}",
        line("SaturatedChi")
    );
    for f in [
        "mech_eps11.svg",
        "mech_chi_c000.svg",
        "mech_gap.svg",
        "mech_strain_stress.svg",
        "mech_local_c000.svg",
        "mech_saturated_chi.svg",
        "mech_sigma_fun.svg",
    ] {
        let p = reports.path().join("msa").join(f);
        assert!(
            std::fs::metadata(&p)
                .map(|m| m.len() > 1000)
                .unwrap_or(false),
            "{f}"
        );
        assert!(md.contains(f), "{f} not in the report");
    }
}

/// Per-particle σ* (eq. 6.5) with power-cell volumes on YADE's consolidated state: the cells
/// tile the wall box, and Σ_p V_p σ*_p is the Love–Weber moment (eq. 6.6) of the sample.
#[test]
fn particle_stresses_average_to_the_love_weber_stress() {
    use porestudy::mechanics::dem::stress::{contact_moment, particle_stresses};
    use porestudy::mechanics::oedometer;
    let st = yade_oedometer_state();
    let p = oedometer::packing_of(&st);
    let net = porestudy::network::build(&p, &Default::default()).unwrap();
    let v = porestudy::network::power_cells::power_cell_volumes(&net, &p);
    let b = p.bbox.size();
    let box_v = b[0] * b[1] * b[2];
    let tot: f64 = v.iter().sum();
    assert!(
        (tot - box_v).abs() < 1e-9 * box_v,
        "Σ V_p {tot} vs box {box_v}"
    );
    assert!(v.iter().all(|x| *x > 0.0), "every sphere has a cell");
    let sig = particle_stresses(st.contacts.iter(), &st.spheres, &v);
    let mut sum = nalgebra::Matrix3::zeros();
    for (s, vp) in sig.iter().zip(&v) {
        sum += s * *vp;
    }
    let m = contact_moment(st.contacts.iter(), &st.spheres);
    let err = (sum - m).abs().max();
    assert!(
        err < 1e-10 * m.abs().max(),
        "Σ V σ* − moment: {err} of {}",
        m.abs().max()
    );
    // The confined state is compressive in yy for the mean particle: σ*_yy < 0 on average.
    let mean_yy = sig.iter().map(|s| s[(1, 1)]).sum::<f64>() / sig.len() as f64;
    assert!(mean_yy < 0.0, "mean σ*_yy {mean_yy}");
}
