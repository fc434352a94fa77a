//! Run metadata shown at the top of a report and stored in the history: where and how the
//! results were produced.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// Who, what and where of one run. Fields the caller cannot know are left empty and shown as
/// "unknown".
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunMeta {
    /// `git rev-parse HEAD` of the source tree, with `-dirty` when it has local changes.
    pub git_commit: String,
    /// UTC date and time of the run, ISO 8601 (`2026-12-13T06:40:00Z`).
    pub date: String,
    /// Host name and CPU model.
    pub machine: String,
    /// Worker threads the run used.
    pub threads: usize,
    /// Program and library versions, by name.
    pub versions: BTreeMap<String, String>,
    /// Seeds beyond the per-record ones (for example the angle sampling seed), by name.
    pub seeds: BTreeMap<String, u64>,
    /// The suite file the bench ran, as given.
    pub suite_file: String,
    /// The command line that produced the run.
    pub command: String,
}

impl RunMeta {
    /// Fills commit, date, machine and thread count from the environment; `repo` is the
    /// source tree whose commit is recorded. Missing tools leave fields empty, never fail.
    pub fn detect(repo: &Path, threads: usize) -> RunMeta {
        let mut versions = BTreeMap::new();
        versions.insert("reports".to_string(), env!("CARGO_PKG_VERSION").to_string());
        RunMeta {
            git_commit: git_commit(repo).unwrap_or_default(),
            date: utc_now_iso(),
            machine: machine_description(),
            threads,
            versions,
            seeds: BTreeMap::new(),
            suite_file: String::new(),
            command: std::env::args().collect::<Vec<_>>().join(" "),
        }
    }
}

fn git_commit(repo: &Path) -> Option<String> {
    let run = |args: &[&str]| {
        Command::new("git")
            .arg("-C")
            .arg(repo)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let head = run(&["rev-parse", "HEAD"])?;
    let dirty = run(&["status", "--porcelain", "--untracked-files=no"])
        .map(|s| !s.is_empty())
        .unwrap_or(false);
    Some(if dirty { format!("{head}-dirty") } else { head })
}

fn machine_description() -> String {
    let host = std::fs::read_to_string("/etc/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown host".into());
    let cpu = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
    });
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    match cpu {
        Some(cpu) => format!(
            "{host} ({cpu}, {cores} cores, {} {})",
            std::env::consts::OS,
            std::env::consts::ARCH
        ),
        None => format!(
            "{host} ({cores} cores, {} {})",
            std::env::consts::OS,
            std::env::consts::ARCH
        ),
    }
}

/// The current UTC time as ISO 8601, without a date library.
pub fn utc_now_iso() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    iso_from_unix(secs)
}

/// Formats Unix seconds as `YYYY-MM-DDTHH:MM:SSZ` (proleptic Gregorian calendar, UTC).
pub fn iso_from_unix(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// Days since 1970-01-01 to (year, month, day): Howard Hinnant's `civil_from_days`.
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_dates_match_known_instants() {
        assert_eq!(iso_from_unix(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 12:34:56 UTC, a leap day in a century leap year.
        assert_eq!(iso_from_unix(951_827_696), "2000-02-29T12:34:56Z");
        // 2026-12-13 06:40:00 UTC.
        assert_eq!(iso_from_unix(1_797_144_000), "2026-12-13T06:40:00Z");
    }
}
