//! Dataset storage: Parquet part files under `<root>/<study>/<table>/part-<run_id>.parquet`.
//!
//! Crash safety: every part is written to `.<name>.tmp` in the same folder, closed (footer
//! written), fsynced and renamed, so a file with the final name is always complete. A run is
//! done when its `runs` part exists; the runner writes that part last. A killed run may leave
//! complete parts of other tables without a `runs` part: readers join on `runs` (analysis does),
//! and the rerun overwrites them with identical content (runs are deterministic).

pub mod schema;

use arrow_array::RecordBatch;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::collections::HashSet;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Toolkit version written into every file.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: parquet: {source}")]
    Parquet {
        path: String,
        #[source]
        source: parquet::errors::ParquetError,
    },
    #[error("arrow: {0}")]
    Arrow(#[from] arrow_schema::ArrowError),
    #[error(
        "{path} holds a dataset of a different study specification (spec hash {found}, this study {expected}); \
         nothing was changed. Use --force to move it aside (renamed to {path}.old-<UTC time>, nothing \
         is deleted) and start a new dataset, or --out to write elsewhere"
    )]
    SpecChanged {
        path: String,
        found: String,
        expected: String,
    },
    #[error("cannot write {path}: the folder {folder} does not exist (create it first)")]
    MissingFolder { path: String, folder: String },
    #[error("{path}: not a porestudy dataset manifest (no `{key} = \"…\"` line)")]
    Manifest { path: String, key: String },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// An open study dataset.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub dir: PathBuf,
    pub spec_hash: String,
    pub study: String,
    /// Where `open(…, force = true)` moved an existing dataset of a different spec.
    pub moved_aside: Option<PathBuf>,
}

/// Name of the manifest file in a dataset folder.
pub const MANIFEST: &str = "manifest.toml";

/// The identity of a dataset, as its manifest records it.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    pub study: String,
    /// Spec hash of the study specification the dataset was created for.
    pub spec_hash: String,
    /// Toolkit version that created it.
    pub version: String,
    /// Code revision that created it (`unknown` for datasets older than this field).
    pub code_revision: String,
}

impl Manifest {
    /// Reads `<dataset>/manifest.toml`.
    pub fn read(dataset: &Path) -> Result<Manifest, StoreError> {
        let path = dataset.join(MANIFEST);
        let text = fs::read_to_string(&path).map_err(io_err(&path))?;
        let get = |key: &str| {
            text.lines().find_map(|l| {
                l.strip_prefix(key)
                    .and_then(|r| r.trim_start().strip_prefix('='))
                    .map(|r| r.trim().trim_matches('"').to_string())
            })
        };
        let need = |key: &str| {
            get(key).ok_or_else(|| StoreError::Manifest {
                path: path.display().to_string(),
                key: key.to_string(),
            })
        };
        Ok(Manifest {
            study: need("study")?,
            spec_hash: need("spec_hash")?,
            version: need("version")?,
            code_revision: get("code_revision").unwrap_or_else(|| "unknown".into()),
        })
    }
}

/// Key-value metadata of a Parquet part file (empty when the file has none).
pub fn part_metadata(path: &Path) -> Result<Vec<(String, String)>, StoreError> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let f = fs::File::open(path).map_err(io_err(path))?;
    let r = SerializedFileReader::new(f).map_err(|source| StoreError::Parquet {
        path: path.display().to_string(),
        source,
    })?;
    Ok(r.metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default())
}

/// Where `--force` moves a dataset of a different spec: `<dir>.old-<UTC stamp>` (a numeric
/// suffix is added if that name exists).
pub fn aside_path(dir: &Path) -> PathBuf {
    let stamp = crate::provenance::utc_stamp(crate::provenance::unix_now());
    let base = format!("{}.old-{stamp}", dir.display());
    let mut p = PathBuf::from(&base);
    let mut k = 1;
    while p.exists() {
        k += 1;
        p = PathBuf::from(format!("{base}-{k}"));
    }
    p
}

impl Dataset {
    /// Opens (or creates) `<root>/<study>`. An existing dataset of a different spec hash is
    /// refused unless `force`, which moves it aside to [`aside_path`] (nothing is deleted).
    /// `sim_spec` (the normalised text the spec hash covers) is recorded in a new manifest.
    /// Leftover temporary files are removed.
    pub fn open(
        root: &Path,
        study: &str,
        spec_hash: &str,
        sim_spec: &str,
        force: bool,
    ) -> Result<Dataset, StoreError> {
        let dir = root.join(study);
        let manifest = dir.join(MANIFEST);
        let mut moved_aside = None;
        if manifest.exists() {
            let found = Manifest::read(&dir)
                .map(|m| m.spec_hash)
                .unwrap_or_default();
            if found != spec_hash {
                if !force {
                    return Err(StoreError::SpecChanged {
                        path: dir.display().to_string(),
                        found,
                        expected: spec_hash.to_string(),
                    });
                }
                let aside = aside_path(&dir);
                fs::rename(&dir, &aside).map_err(io_err(&aside))?;
                moved_aside = Some(aside);
            }
        }
        fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        if !manifest.exists() {
            let body = format!(
                "# porestudy dataset manifest\nstudy = \"{study}\"\nspec_hash = \"{spec_hash}\"\nversion = \"{VERSION}\"\ncode_revision = \"{}\"\n\n# the simulation specification the spec hash covers (normalised study file\n# without title and [analysis])\n{}",
                crate::provenance::CODE_REVISION,
                sim_spec.lines().map(|l| format!("# {l}\n")).collect::<String>()
            );
            write_atomic(&manifest, body.as_bytes())?;
        }
        let ds = Dataset {
            dir,
            spec_hash: spec_hash.to_string(),
            study: study.to_string(),
            moved_aside,
        };
        ds.remove_temporaries()?;
        Ok(ds)
    }

    fn remove_temporaries(&self) -> Result<(), StoreError> {
        for entry in fs::read_dir(&self.dir)
            .map_err(io_err(&self.dir))?
            .flatten()
        {
            let p = entry.path();
            if p.is_dir() {
                for e in fs::read_dir(&p).map_err(io_err(&p))?.flatten() {
                    let name = e.file_name().to_string_lossy().into_owned();
                    // Only old temporaries: another shard may be writing a fresh one right now.
                    let old = e
                        .metadata()
                        .and_then(|m| m.modified())
                        .ok()
                        .and_then(|t| t.elapsed().ok())
                        .is_some_and(|age| age.as_secs() > 3600);
                    if name.starts_with('.') && name.ends_with(".tmp") && old {
                        let _ = fs::remove_file(e.path());
                    }
                }
            }
        }
        Ok(())
    }

    /// Folder of a table.
    pub fn table_dir(&self, table: &str) -> PathBuf {
        self.dir.join(table)
    }

    /// Path of a run's part file.
    pub fn part_path(&self, table: &str, run_id: &str) -> PathBuf {
        self.table_dir(table).join(format!("part-{run_id}.parquet"))
    }

    /// Run ids whose `runs` part exists (done runs).
    pub fn done_runs(&self) -> Result<HashSet<String>, StoreError> {
        let dir = self.table_dir("runs");
        let mut out = HashSet::new();
        if !dir.exists() {
            return Ok(out);
        }
        for e in fs::read_dir(&dir).map_err(io_err(&dir))?.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(id) = name
                .strip_prefix("part-")
                .and_then(|s| s.strip_suffix(".parquet"))
            {
                out.insert(id.to_string());
            }
        }
        Ok(out)
    }

    /// Writes one part file atomically, with the spec hash and version in its metadata.
    pub fn write_part(
        &self,
        table: &str,
        run_id: &str,
        batch: &RecordBatch,
    ) -> Result<PathBuf, StoreError> {
        let dir = self.table_dir(table);
        fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        let path = self.part_path(table, run_id);
        write_parquet(&path, table, &self.study, &self.spec_hash, batch)?;
        Ok(path)
    }
}

/// Writes one Parquet file atomically (temporary file + fsync + rename) with porestudy's
/// metadata: study, spec hash, version, code revision, table.
pub fn write_parquet(
    path: &Path,
    table: &str,
    study: &str,
    spec_hash: &str,
    batch: &RecordBatch,
) -> Result<(), StoreError> {
    {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
        let perr = |source| StoreError::Parquet {
            path: path.display().to_string(),
            source,
        };
        let props = WriterProperties::builder()
            .set_compression(Compression::ZSTD(ZstdLevel::default()))
            .set_created_by(format!("porestudy {VERSION}"))
            .set_key_value_metadata(Some(vec![
                KeyValue::new("porestudy.study".to_string(), study.to_string()),
                KeyValue::new("porestudy.spec_hash".to_string(), spec_hash.to_string()),
                KeyValue::new("porestudy.version".to_string(), VERSION.to_string()),
                KeyValue::new(
                    "porestudy.code_revision".to_string(),
                    crate::provenance::CODE_REVISION.to_string(),
                ),
                KeyValue::new("porestudy.table".to_string(), table.to_string()),
            ]))
            .build();
        let file = fs::File::create(&tmp).map_err(io_err(&tmp))?;
        let mut w = ArrowWriter::try_new(file, batch.schema(), Some(props)).map_err(perr)?;
        w.write(batch).map_err(perr)?;
        let file = w.into_inner().map_err(perr)?;
        file.sync_all().map_err(io_err(&tmp))?;
        drop(file);
        fs::rename(&tmp, path).map_err(io_err(path))?;
        Ok(())
    }
}

/// Writes bytes to `path` atomically (temporary file + fsync + rename).
/// Errors name `path` (the file the user asked for), never the temporary file.
/// An existing path that is not a regular file (`/dev/null`, `/dev/stdout`, a FIFO) is written
/// in place: renaming over it would replace the device or pipe with a regular file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    if fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        return fs::OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|mut f| f.write_all(bytes))
            .map_err(io_err(path));
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !folder.is_dir() {
        return Err(StoreError::MissingFolder {
            path: path.display().to_string(),
            folder: folder.display().to_string(),
        });
    }
    let tmp = path.with_file_name(format!(
        ".{}.{}.tmp",
        path.file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        std::process::id()
    ));
    let write = || -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = fs::remove_file(&tmp);
        io_err(path)(e)
    })
}

/// Reads every record batch of a Parquet file (used by tests and checks).
pub fn read_parquet(path: &Path) -> Result<Vec<RecordBatch>, StoreError> {
    let perr = |source| StoreError::Parquet {
        path: path.display().to_string(),
        source,
    };
    let f = fs::File::open(path).map_err(io_err(path))?;
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .map_err(perr)?
        .build()
        .map_err(perr)?;
    reader
        .collect::<Result<Vec<_>, _>>()
        .map_err(StoreError::Arrow)
}
