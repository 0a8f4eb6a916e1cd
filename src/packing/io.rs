//! Packing files.
//!
//! **YADE-style text** (as in `tests/fixtures/yade`): line 1
//! `# xmin=.. ymin=.. zmin=.. xmax=.. ymax=.. zmax=.. n=..` (other `key=value` pairs allowed and
//! ignored; `n` optional but checked when present), then one `x y z r` line per sphere, SI units,
//! whitespace separated. Blank lines and further `#` lines are ignored.
//!
//! **CSV**: the same `# xmin=…` header line, then the column header `x,y,z,r`, then one
//! comma-separated row per sphere.
//!
//! Readers reject, with file, line and reason: a missing or incomplete header, a wrong column
//! count, non-numbers, NaN/∞, non-positive radii, centres outside the box or spheres crossing a
//! wall by more than [`MAX_WALL_PENETRATION`] (5 %) of their radius, a count different from `n`, and (after reading) two
//! spheres with the same centre or one sphere inside another.

use super::{grid, Aabb, Packing, PackingError};
use std::fmt::Write as _;
use std::path::Path;

/// File format of a packing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Text,
    Csv,
}

impl Format {
    /// `.csv` → CSV, anything else → YADE-style text.
    pub fn from_path(path: &Path) -> Format {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("csv") => Format::Csv,
            _ => Format::Text,
        }
    }
}

/// Largest wall penetration accepted by the readers (and by the runner's hygiene check,
/// `network::hygiene`), as a fraction of the sphere radius: 5 %. Consolidated DEM states press
/// into their walls (YADE's oedometer state `tests/fixtures/yade-mech/oed_N1000_s1_trap_packing.txt`
/// by up to ≈ 2.5 % of r); more than that is an input error (void volumes of wall pores can
/// turn negative).
pub const MAX_WALL_PENETRATION: f64 = 0.05;

/// Reads a packing file (format from the extension).
pub fn read(path: &Path) -> Result<Packing, PackingError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| PackingError::Io {
        file: file.clone(),
        source,
    })?;
    parse(&text, &file, Format::from_path(path))
}

/// Parses packing text; `file` names the source in error messages.
pub fn parse(text: &str, file: &str, format: Format) -> Result<Packing, PackingError> {
    let perr = |line: usize, reason: String| PackingError::Parse {
        file: file.to_string(),
        line,
        reason,
    };
    let mut lines = text.lines().enumerate();
    // Header.
    let (hline, header) = loop {
        match lines.next() {
            None => {
                return Err(perr(
                    1,
                    "empty file: expected a `# xmin=.. ymin=.. … zmax=..` header".into(),
                ))
            }
            Some((_, l)) if l.trim().is_empty() => continue,
            Some((i, l)) => break (i + 1, l.trim()),
        }
    };
    let Some(body) = header.strip_prefix('#') else {
        return Err(perr(
            hline,
            format!("missing header: expected `# xmin=.. ymin=.. zmin=.. xmax=.. ymax=.. zmax=..`, found `{}`", clip(header)),
        ));
    };
    let mut keys: [Option<f64>; 6] = [None; 6];
    let mut n_decl: Option<usize> = None;
    const NAMES: [&str; 6] = ["xmin", "ymin", "zmin", "xmax", "ymax", "zmax"];
    for tok in body.split_whitespace() {
        let Some((k, v)) = tok.split_once('=') else {
            continue;
        };
        if let Some(pos) = NAMES.iter().position(|n| *n == k) {
            let val = v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    perr(
                        hline,
                        format!("header value {k}={v} is not a finite number"),
                    )
                })?;
            keys[pos] = Some(val);
        } else if k == "n" {
            n_decl = Some(v.parse::<usize>().map_err(|_| {
                perr(
                    hline,
                    format!("header value n={v} is not a non-negative integer"),
                )
            })?);
        }
    }
    let mut b = [0.0; 6];
    for (i, k) in keys.iter().enumerate() {
        b[i] = k.ok_or_else(|| perr(hline, format!("header lacks `{}=`", NAMES[i])))?;
    }
    let bbox = Aabb::new([b[0], b[1], b[2]], [b[3], b[4], b[5]]);
    if !bbox.is_valid() {
        return Err(perr(
            hline,
            format!(
                "box has a non-positive edge: min {:?}, max {:?}",
                bbox.min, bbox.max
            ),
        ));
    }
    let sep = match format {
        Format::Text => None,
        Format::Csv => Some(','),
    };
    let mut centers = Vec::new();
    let mut radii = Vec::new();
    let mut lines_of = Vec::new();
    let mut saw_csv_header = format == Format::Text;
    for (i, raw) in lines {
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = match sep {
            None => l.split_whitespace().collect(),
            Some(c) => l.split(c).map(str::trim).collect(),
        };
        if !saw_csv_header {
            if cols != ["x", "y", "z", "r"] {
                return Err(perr(
                    i + 1,
                    format!(
                        "expected the CSV column header `x,y,z,r`, found `{}`",
                        clip(l)
                    ),
                ));
            }
            saw_csv_header = true;
            continue;
        }
        if cols.len() != 4 {
            return Err(perr(
                i + 1,
                format!("expected 4 columns (x y z r), found {}", cols.len()),
            ));
        }
        let mut v = [0.0; 4];
        for (k, c) in cols.iter().enumerate() {
            v[k] = c.parse::<f64>().map_err(|_| {
                perr(
                    i + 1,
                    format!(
                        "column {} `{}` is not a number",
                        ["x", "y", "z", "r"][k],
                        clip(c)
                    ),
                )
            })?;
            if !v[k].is_finite() {
                return Err(perr(
                    i + 1,
                    format!(
                        "column {} is {} (NaN and ∞ are not allowed)",
                        ["x", "y", "z", "r"][k],
                        c
                    ),
                ));
            }
        }
        if v[3] <= 0.0 {
            return Err(perr(i + 1, format!("radius {} must be positive", v[3])));
        }
        for k in 0..3 {
            let (lo, hi) = (bbox.min[k], bbox.max[k]);
            let axis = ["x", "y", "z"][k];
            if v[k] < lo || v[k] > hi {
                return Err(perr(
                    i + 1,
                    format!("centre {axis} = {} lies outside the box [{lo}, {hi}]", v[k]),
                ));
            }
            let pen = (lo - (v[k] - v[3])).max((v[k] + v[3]) - hi);
            if pen > MAX_WALL_PENETRATION * v[3] {
                return Err(perr(
                    i + 1,
                    format!(
                        "sphere {} (0-based) crosses the {axis}_{} wall by {:.4} of its radius (limit {MAX_WALL_PENETRATION})",
                        centers.len(),
                        if lo - (v[k] - v[3]) >= (v[k] + v[3]) - hi { "min" } else { "max" },
                        pen / v[3]
                    ),
                ));
            }
        }
        centers.push([v[0], v[1], v[2]]);
        radii.push(v[3]);
        lines_of.push(i + 1);
    }
    if !saw_csv_header {
        return Err(perr(
            hline + 1,
            "missing the CSV column header `x,y,z,r`".into(),
        ));
    }
    if let Some(n) = n_decl {
        if n != radii.len() {
            return Err(perr(
                hline,
                format!(
                    "header says n={n} but the file holds {} spheres",
                    radii.len()
                ),
            ));
        }
    }
    let p = Packing {
        bbox,
        centers,
        radii,
    };
    if let Some((i, j, reason)) = find_unsupported_pair(&p) {
        return Err(perr(
            lines_of[j],
            format!("sphere {j} {reason} sphere {i} (line {})", lines_of[i]),
        ));
    }
    Ok(p)
}

/// First pair the pore-network model cannot handle: identical centres, or one sphere entirely
/// inside another (|c_i − c_j| + r_small ≤ r_big). Returns (i, j, reason) with i < j.
pub fn find_unsupported_pair(p: &Packing) -> Option<(usize, usize, &'static str)> {
    let mut bad = None;
    let rmin = p.radii.iter().cloned().fold(f64::INFINITY, f64::min);
    grid::for_pairs_within(&p.centers, &p.radii, 0.0, |i, j, gap| {
        if bad.is_some() {
            return;
        }
        let d = gap + p.radii[i] + p.radii[j];
        if d <= 1e-12 * rmin {
            bad = Some((i, j, "has the same centre as"));
        } else if d + p.radii[i].min(p.radii[j]) <= p.radii[i].max(p.radii[j]) {
            bad = Some((i, j, "lies entirely inside or contains"));
        }
    });
    bad
}

fn clip(s: &str) -> String {
    if s.chars().count() > 60 {
        format!("{}…", s.chars().take(60).collect::<String>())
    } else {
        s.to_string()
    }
}

/// Serialises a packing (full round-trip precision: `{:e}` prints the shortest exact form).
pub fn to_string(p: &Packing, format: Format) -> String {
    let b = &p.bbox;
    let mut s = String::with_capacity(64 * (p.len() + 2));
    let _ = writeln!(
        s,
        "# xmin={:e} ymin={:e} zmin={:e} xmax={:e} ymax={:e} zmax={:e} n={} porosity={:.6}",
        b.min[0],
        b.min[1],
        b.min[2],
        b.max[0],
        b.max[1],
        b.max[2],
        p.len(),
        p.box_porosity()
    );
    if format == Format::Csv {
        s.push_str("x,y,z,r\n");
    }
    let sep = if format == Format::Csv { ',' } else { ' ' };
    for (c, r) in p.centers.iter().zip(&p.radii) {
        let _ = writeln!(s, "{:e}{sep}{:e}{sep}{:e}{sep}{:e}", c[0], c[1], c[2], r);
    }
    s
}

/// Writes a packing atomically (temporary file in the same folder, then rename).
pub fn write(p: &Packing, path: &Path) -> Result<(), PackingError> {
    let file = path.display().to_string();
    let io = |source| PackingError::Io {
        file: file.clone(),
        source,
    };
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, to_string(p, Format::from_path(path))).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HDR: &str = "# xmin=0 ymin=0 zmin=0 xmax=1 ymax=2 zmax=1 n=2\n";

    fn err(text: &str) -> String {
        parse(text, "t.txt", Format::Text).unwrap_err().to_string()
    }

    #[test]
    fn reads_and_round_trips() {
        let t = format!("{HDR}0.25 0.5 0.25 0.2\n0.75 1.5 0.75 0.1\n");
        let p = parse(&t, "t.txt", Format::Text).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p.bbox.max, [1.0, 2.0, 1.0]);
        for f in [Format::Text, Format::Csv] {
            let q = parse(&to_string(&p, f), "r", f).unwrap();
            assert_eq!(p, q, "{f:?}");
        }
        // Irrational values survive bit for bit.
        let p2 = Packing {
            bbox: p.bbox,
            centers: vec![[1.0 / 3.0, 0.1 + 0.2, std::f64::consts::FRAC_1_SQRT_2]],
            radii: vec![0.123_456_789_012_345_68],
        };
        assert_eq!(
            parse(&to_string(&p2, Format::Text), "r", Format::Text).unwrap(),
            p2
        );
    }

    #[test]
    fn rejections_name_line_and_reason() {
        assert!(err("0.5 0.5 0.5 0.1\n").contains("t.txt:1: missing header"));
        assert!(err("# xmin=0 ymin=0 zmin=0 xmax=1 ymax=1\n").contains("lacks `zmax=`"));
        assert!(err(&format!("{HDR}0.5 0.5 0.5 0.1\n0.5 0.5 0.5\n"))
            .contains("t.txt:3: expected 4 columns"));
        assert!(err(&format!("{HDR}0.5 NaN 0.5 0.1\n")).contains("t.txt:2: column y is NaN"));
        assert!(err(&format!("{HDR}0.5 0.5 0.5 -0.1\n"))
            .contains("t.txt:2: radius -0.1 must be positive"));
        assert!(err(&format!("{HDR}0.5 2.5 0.5 0.1\n"))
            .contains("t.txt:2: centre y = 2.5 lies outside"));
        assert!(err(&format!("{HDR}0.5 0.05 0.5 0.2\n")).contains(
            "t.txt:2: sphere 0 (0-based) crosses the y_min wall by 0.7500 of its radius"
        ));
        assert!(err(&format!("{HDR}0.5 0.5 0.5 abc\n")).contains("column r `abc` is not a number"));
        assert!(err(&format!("{HDR}0.5 0.5 0.5 0.1\n")).contains("n=2 but the file holds 1"));
        assert!(err(&format!("{HDR}0.5 0.5 0.5 0.1\n0.5 0.5 0.5 0.1\n"))
            .contains("t.txt:3: sphere 1 has the same centre as sphere 0"));
        assert!(
            err(&format!("{HDR}0.5 0.5 0.5 0.3\n0.55 0.5 0.5 0.1\n")).contains("entirely inside")
        );
        let e = parse(&format!("{HDR}0.5,0.5,0.5,0.1\n"), "t.csv", Format::Csv)
            .unwrap_err()
            .to_string();
        assert!(e.contains("t.csv:2: expected the CSV column header"), "{e}");
    }

    #[test]
    fn fixture_packings_load_with_their_porosity() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/yade");
        for name in [
            "packing_N400",
            "packing_N1000",
            "packing_N1000_f0",
            "packing_N4000",
        ] {
            let p = read(&dir.join(format!("{name}.txt"))).unwrap();
            let json = std::fs::read_to_string(dir.join(format!("{name}.txt.json"))).unwrap();
            let want = json_number(&json, "porosity").unwrap();
            let n = json_number(&json, "n").unwrap() as usize;
            assert_eq!(p.len(), n, "{name}");
            assert!(
                (p.box_porosity() - want).abs() < 1e-6,
                "{name}: {} vs {want}",
                p.box_porosity()
            );
        }
    }

    /// Wall crossings: ≤ 5 % of r is accepted, 10 % is an input error naming file, line, sphere,
    /// wall and value.
    #[test]
    fn wall_crossing_tolerance_is_five_percent_of_r() {
        let hdr = "# xmin=0 ymin=0 zmin=0 xmax=1 ymax=1 zmax=1\n";
        let ok = format!("{hdr}0.5 0.5 0.5 0.1\n0.902 0.25 0.25 0.1\n");
        let p = parse(&ok, "t.txt", Format::Text).unwrap();
        assert_eq!(p.len(), 2);
        let bad = format!("{hdr}0.5 0.5 0.5 0.1\n0.91 0.25 0.25 0.1\n");
        let e = parse(&bad, "t.txt", Format::Text).unwrap_err().to_string();
        assert!(
            e.contains("t.txt:3: sphere 1 (0-based) crosses the x_max wall by 0.1000 of its radius (limit 0.05)"),
            "{e}"
        );
    }

    /// The consolidated YADE oedometer state (tests/fixtures/yade-mech, spheres pressed into the
    /// walls by up to ≈ 2.5 % of r) is accepted.
    #[test]
    fn consolidated_yade_state_is_accepted() {
        let f = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/yade-mech/oed_N1000_s1_trap_packing.txt");
        let p = read(&f).unwrap();
        assert_eq!(p.len(), 1000);
        let worst = (0..p.len())
            .flat_map(|k| {
                let (c, r) = (p.centers[k], p.radii[k]);
                (0..3).flat_map(move |a| {
                    [
                        (p.bbox.min[a] - (c[a] - r)) / r,
                        (c[a] + r - p.bbox.max[a]) / r,
                    ]
                })
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            worst > 0.01 && worst < MAX_WALL_PENETRATION,
            "worst crossing {worst}"
        );
    }

    /// Minimal reader of a top-level numeric field of a JSON text (tests only).
    fn json_number(json: &str, key: &str) -> Option<f64> {
        let pat = format!("\"{key}\":");
        let at = json.find(&pat)? + pat.len();
        let rest = json[at..].trim_start();
        let end = rest.find([',', '\n', '}']).unwrap_or(rest.len());
        rest[..end].trim().parse().ok()
    }
}
