//! The one build time of a release: `SOURCE_DATE_EPOCH` when set (the
//! reproducible-builds convention), else the commit time of `HEAD`. It stamps the
//! ZIP entries and `generationDateAndTime`, so the same inputs give the same FMU.

use std::path::Path;
use std::process::Command;

/// Seconds since 1970-01-01T00:00:00Z: `SOURCE_DATE_EPOCH`, else `git log -1
/// --format=%ct` in `root`, else an error saying how to set it.
pub fn source_date_epoch(root: &Path) -> Result<i64, String> {
    if let Ok(v) = std::env::var("SOURCE_DATE_EPOCH") {
        return v
            .trim()
            .parse()
            .map_err(|e| format!("SOURCE_DATE_EPOCH={v}: not an integer number of seconds ({e})"));
    }
    let out = Command::new("git")
        .current_dir(root)
        .args(["log", "-1", "--format=%ct", "HEAD"])
        .output()
        .map_err(|e| format!("cannot run git for the commit time ({e}); set SOURCE_DATE_EPOCH"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "no commit time from git ({}); set SOURCE_DATE_EPOCH",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    text.trim()
        .parse()
        .map_err(|e| format!("git log printed {text:?} ({e}); set SOURCE_DATE_EPOCH"))
}

/// UTC calendar fields (year, month 1–12, day 1–31, hour, minute, second) of a
/// Unix time (proleptic Gregorian calendar, days-from-civil inverted).
pub fn civil(unix: i64) -> (i64, u32, u32, u32, u32, u32) {
    let days = unix.div_euclid(86_400);
    let secs = unix.rem_euclid(86_400);
    // Shift the epoch to 0000-03-01 so that leap days end each 4/100/400-year cycle.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // day of era, 0..=146096
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // 0..=399
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // 0..=365, from March 1st
    let mp = (5 * doy + 2) / 153; // month from March, 0..=11
    let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = yoe + era * 400 + i64::from(month <= 2);
    let (h, m, s) = (secs / 3600, secs / 60 % 60, secs % 60);
    (year, month, day, h as u32, m as u32, s as u32)
}

/// ISO 8601 UTC (`2026-12-16T06:27:59Z`), as `generationDateAndTime` wants it.
pub fn iso8601(unix: i64) -> String {
    let (y, mo, d, h, mi, s) = civil(unix);
    format!("{y:04}-{mo:02}-{d:02}T{h:02}:{mi:02}:{s:02}Z")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calendar_against_known_dates() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00Z");
        assert_eq!(iso8601(951_782_400), "2000-02-29T00:00:00Z"); // 400-year leap day
        assert_eq!(iso8601(1_709_251_199), "2024-02-29T23:59:59Z");
        assert_eq!(iso8601(-1), "1969-12-31T23:59:59Z");
        assert_eq!(iso8601(4_107_542_400), "2100-03-01T00:00:00Z"); // 2100 is no leap year
    }

    #[test]
    fn days_step_by_one_across_four_centuries() {
        // Consecutive days give consecutive calendar dates (independent check of
        // month lengths and leap years from 1900 to 2300).
        let mut prev = civil(-2_208_988_800); // 1900-01-01
        assert_eq!(prev, (1900, 1, 1, 0, 0, 0));
        for k in 1..(400 * 366) {
            let t = -2_208_988_800 + k * 86_400;
            let c = civil(t);
            let (y, m, d) = (prev.0, prev.1, prev.2);
            let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
            let len = [
                31,
                if leap { 29 } else { 28 },
                31,
                30,
                31,
                30,
                31,
                31,
                30,
                31,
                30,
                31,
            ];
            let next = if d < len[m as usize - 1] {
                (y, m, d + 1)
            } else if m < 12 {
                (y, m + 1, 1)
            } else {
                (y + 1, 1, 1)
            };
            assert_eq!((c.0, c.1, c.2), next, "at {t}");
            prev = c;
        }
    }
}
