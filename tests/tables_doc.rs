//! docs/tables.md is the table registry's `runner::tables::markdown()`: the docs list every
//! table and column a study writes. `PORESTUDY_BLESS=1 cargo test --release --test tables_doc`
//! rewrites the file (the environment is read here, in the test, not by library code).

#[test]
fn tables_doc_is_current() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/tables.md");
    let want = porestudy::runner::tables::markdown();
    if std::env::var_os("PORESTUDY_BLESS").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "{} is out of date: rerun this test with PORESTUDY_BLESS=1",
        path.display()
    );
}
