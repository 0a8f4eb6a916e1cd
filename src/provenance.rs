//! Provenance of datasets and reports: the code revision the binary was built from and the
//! current UTC time (for report dates and the names of datasets moved aside by `--force`).

/// Git commit of the sources this binary was built from, with `-dirty` when `src/`, `build.rs`,
/// `Cargo.toml`, `Cargo.lock` or `studies/quickstart.toml` had uncommitted changes at build
/// time; `unknown` without git (or the value of `PORESTUDY_REVISION` at build time). Set by
/// `build.rs`.
pub const CODE_REVISION: &str = env!("PORESTUDY_CODE_REVISION");

/// Seconds since the Unix epoch now (0 if the clock is before 1970).
pub fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

/// (year, month, day, hour, minute, second) in UTC of a Unix time (proleptic Gregorian
/// calendar; days-to-civil algorithm of H. Hinnant, "chrono-Compatible Low-Level Date
/// Algorithms").
pub fn utc(secs: u64) -> (i64, u32, u32, u32, u32, u32) {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (
        y,
        m,
        d,
        (rem / 3600) as u32,
        (rem % 3600 / 60) as u32,
        (rem % 60) as u32,
    )
}

/// `2026-12-16 03:45 UTC`.
pub fn utc_date_time(secs: u64) -> String {
    let (y, mo, d, h, mi, _) = utc(secs);
    format!("{y:04}-{mo:02}-{d:02} {h:02}:{mi:02} UTC")
}

/// `20261216T034512Z` (for file names).
pub fn utc_stamp(secs: u64) -> String {
    let (y, mo, d, h, mi, s) = utc(secs);
    format!("{y:04}{mo:02}{d:02}T{h:02}{mi:02}{s:02}Z")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates() {
        assert_eq!(utc(0), (1970, 1, 1, 0, 0, 0));
        // 2000-02-29 12:34:56 UTC = 951827696 (leap day of a century leap year).
        assert_eq!(utc(951_827_696), (2000, 2, 29, 12, 34, 56));
        // 2026-12-16 03:32:43 UTC.
        assert_eq!(utc(1_797_391_963), (2026, 12, 16, 3, 32, 43));
        assert_eq!(utc_stamp(951_827_696), "20000229T123456Z");
        assert_eq!(utc_date_time(0), "1970-01-01 00:00 UTC");
    }

    #[test]
    fn revision_is_set() {
        assert!(!CODE_REVISION.is_empty());
    }
}
