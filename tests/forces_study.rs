//! `[observe] forces_at`: the `grain_forces` and `force_sums` tables of a study run (issue 12).
use arrow_array::{Array, Float64Array, RecordBatch, StringArray, UInt32Array};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use porestudy::runner::{self, ProgressMode, RunOptions};
use porestudy::study::Study;
use std::path::Path;

/// The batches of the single part file in `dir`.
fn read_table(dir: &Path) -> Vec<RecordBatch> {
    let mut batches = Vec::new();
    let mut files = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "parquet") {
            let f = std::fs::File::open(&path).unwrap();
            let r = ParquetRecordBatchReaderBuilder::try_new(f)
                .unwrap()
                .build()
                .unwrap();
            batches.extend(r.map(|b| b.unwrap()));
            files += 1;
        }
    }
    assert_eq!(files, 1, "{}", dir.display());
    batches
}

fn rows(b: &[RecordBatch]) -> usize {
    b.iter().map(|x| x.num_rows()).sum()
}

fn f64s(b: &[RecordBatch], name: &str) -> Vec<f64> {
    b.iter()
        .flat_map(|x| {
            let a = x.column_by_name(name).unwrap();
            let a = a.as_any().downcast_ref::<Float64Array>().unwrap().clone();
            (0..a.len()).map(move |i| a.value(i))
        })
        .collect()
}

fn u32s(b: &[RecordBatch], name: &str) -> Vec<u32> {
    b.iter()
        .flat_map(|x| {
            let a = x.column_by_name(name).unwrap();
            let a = a.as_any().downcast_ref::<UInt32Array>().unwrap().clone();
            (0..a.len()).map(move |i| a.value(i))
        })
        .collect()
}

fn strs(b: &[RecordBatch], name: &str) -> Vec<String> {
    b.iter()
        .flat_map(|x| {
            let a = x.column_by_name(name).unwrap();
            let a = a.as_any().downcast_ref::<StringArray>().unwrap().clone();
            (0..a.len()).map(move |i| a.value(i).to_string())
        })
        .collect()
}

#[test]
fn study_writes_grain_forces_and_step_sums() {
    let text =
        "name = \"forces\"\n[packing]\nfiles = [\"tests/fixtures/yade/packing_N1000.txt\"]\n\
                [observe]\nlayers = 0\nforces_at = [8.5, 25]\n";
    let s = Study::parse(text, "forces.toml", Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap();
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out: out.path().to_path_buf(),
        jobs: 1,
        shard: None,
        force: false,
        progress: ProgressMode::Quiet,
        max_seeds: None,
    };
    runner::run_study(&s, &opts).unwrap();
    let g = read_table(&out.path().join("forces/grain_forces"));
    let sums = read_table(&out.path().join("forces/force_sums"));
    let nb = 6 + 1000;
    assert_eq!(rows(&g), 2 * nb);
    assert_eq!(rows(&sums), 201);
    let (step, kind) = (u32s(&g, "step"), strs(&g, "kind"));
    assert_eq!((step[0], step[nb]), (68, 200));
    assert_eq!((kind[5].as_str(), kind[6].as_str()), ("wall", "sphere"));
    let (fy, fcy, fty) = (f64s(&g, "fy"), f64s(&g, "fcy"), f64s(&g, "fty"));
    let (bottom, top, sph) = (
        f64s(&sums, "f_bottom_y"),
        f64s(&sums, "f_top_y"),
        f64s(&sums, "spheres_fy"),
    );
    for (d, k) in [(0usize, 68usize), (1, 200)] {
        let rows = d * nb..(d + 1) * nb;
        let scale = rows.clone().map(|i| fy[i].abs()).fold(0.0, f64::max);
        // F = F^c + F^t*; Σ over all bodies = 0 (every pore's vectors close)
        for i in rows.clone() {
            assert!((fy[i] - (fcy[i] + fty[i])).abs() <= 1e-15 * scale);
        }
        let total: f64 = rows.clone().map(|i| fy[i]).sum();
        assert!(total.abs() <= 1e-9 * scale, "Σ F_y = {total}");
        // the incremental per-step sums agree with the full evaluation at that step
        let r0 = d * nb;
        assert!((bottom[k] - fy[r0 + 2]).abs() <= 1e-12 * scale);
        assert!((top[k] - fy[r0 + 3]).abs() <= 1e-12 * scale);
        let s: f64 = (r0 + 6..r0 + nb).map(|i| fy[i]).sum();
        assert!((sph[k] - s).abs() <= 1e-10 * scale);
        // the water below pulls the grains down: Σ F_y < 0 (YADE: −0.98·pc·Lx·Lz)
        assert!(s < 0.0);
    }
}
