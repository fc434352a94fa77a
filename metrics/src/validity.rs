//! The ranges of every value of a results record that reaches a table or a plot, and the
//! rule that keeps the rest out: a record read from `results.jsonl` with a value outside its
//! range (a hand-edited or corrupted file; JSON cannot hold NaN, but 1e308 or −5 it can)
//! becomes an error record naming the value, so tables, statistics and plots only ever see
//! finite, in-range numbers and the failure is listed with its reason.
//!
//! | value | range |
//! |---|---|
//! | `ss`, `nl`, `sl`, `cs`, `ss_nominal`, `cs_nominal`, `design_ss`, `design_cs` and each view's `ss`, `nl`, `cs` | [0, 1] (DESIGN.md §6) |
//! | each view's `elevation_deg` | [−90, 90] |
//! | each view's `azimuth_deg` | [−360, 360] |
//! | `time_s` | [0, [`MAX_TIME_S`]] |
//! | `peak_rss_bytes` | [0, [`MAX_RSS_BYTES`]] |
//! | printability: volume, area, thinnest wall, bounding box | finite; volume, area and wall ≥ 0 |

use crate::results::BenchRecord;

/// Longest design wall time a record may hold: 30 days. A real design takes seconds to
/// hours; a larger number is a corrupted record (and would make the time axis meaningless).
pub const MAX_TIME_S: f64 = 30.0 * 24.0 * 3600.0;

/// Largest peak memory a record may hold: 1 TiB.
pub const MAX_RSS_BYTES: u64 = 1 << 40;

/// The first value of `r` outside its range, as `field = value (expected …)`; `None` when
/// every value is in range. Error records are not checked (their metrics are meaningless).
pub fn out_of_range(r: &BenchRecord) -> Option<String> {
    if r.error.is_some() {
        return None;
    }
    let mut checks: Vec<(String, f64, f64, f64)> = vec![
        ("ss".into(), r.ss, 0.0, 1.0),
        ("nl".into(), r.nl, 0.0, 1.0),
        ("sl".into(), r.sl, 0.0, 1.0),
        ("time_s".into(), r.time_s, 0.0, MAX_TIME_S),
    ];
    let optional = [
        ("cs", r.cs),
        ("ss_nominal", r.ss_nominal),
        ("cs_nominal", r.cs_nominal),
        ("design_ss", r.design_ss),
        ("design_cs", r.design_cs),
    ];
    for (name, v) in optional {
        if let Some(v) = v {
            checks.push((name.into(), v, 0.0, 1.0));
        }
    }
    for (i, v) in r.views.iter().enumerate() {
        let name = |f: &str| format!("views[{i}].{f}");
        checks.push((name("ss"), v.ss, 0.0, 1.0));
        checks.push((name("nl"), v.nl, 0.0, 1.0));
        if let Some(cs) = v.cs {
            checks.push((name("cs"), cs, 0.0, 1.0));
        }
        checks.push((name("elevation_deg"), v.elevation_deg, -90.0, 90.0));
        checks.push((name("azimuth_deg"), v.azimuth_deg, -360.0, 360.0));
    }
    let p = &r.printability;
    for (name, v) in [
        ("volume_cm3", p.volume_cm3),
        ("area_cm2", p.area_cm2),
        ("thinnest_wall_mm", p.thinnest_wall_mm),
    ] {
        checks.push((format!("printability.{name}"), v, 0.0, f64::MAX));
    }
    for (k, v) in p.bbox_min.iter().chain(&p.bbox_max).enumerate() {
        let name = if k < 3 { "bbox_min" } else { "bbox_max" };
        checks.push((
            format!("printability.{name}[{}]", k % 3),
            *v,
            f64::MIN,
            f64::MAX,
        ));
    }
    if let Some((name, v, lo, hi)) = checks
        .into_iter()
        .find(|&(_, v, lo, hi)| !(v.is_finite() && (lo..=hi).contains(&v)))
    {
        let expected = if lo == f64::MIN {
            "a finite number".to_string()
        } else if hi == f64::MAX {
            format!("a finite number ≥ {lo}")
        } else {
            format!("in [{lo}, {hi}]")
        };
        return Some(format!(
            "{name} = {v:e} is out of range (expected {expected})"
        ));
    }
    if r.peak_rss_bytes > MAX_RSS_BYTES {
        return Some(format!(
            "peak_rss_bytes = {} is out of range (expected at most {MAX_RSS_BYTES})",
            r.peak_rss_bytes
        ));
    }
    None
}

/// `r`, or `r` as an error record when a value is out of range (the reason says which).
pub fn checked(mut r: BenchRecord) -> BenchRecord {
    if let Some(problem) = out_of_range(&r) {
        r.error = Some(format!("invalid record: {problem}"));
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::{Printability, ViewMetrics};

    fn record() -> BenchRecord {
        BenchRecord {
            suite: "s".into(),
            pair_id: "p".into(),
            category: "latin".into(),
            config: "Full".into(),
            method: "automia".into(),
            grid: 32,
            iters: 100,
            seed: 0,
            front: "a.png".into(),
            mirror: "b.png".into(),
            ss: 0.9,
            cs: Some(0.02),
            nl: 0.05,
            sl: 0.98,
            ss_nominal: Some(0.93),
            cs_nominal: Some(0.02),
            design_ss: Some(0.95),
            design_cs: None,
            time_s: 12.0,
            wall_s: 14.0,
            commit: String::new(),
            peak_rss_bytes: 1 << 26,
            printability: Printability::default(),
            views: vec![ViewMetrics {
                angle_index: 0,
                elevation_deg: 40.0,
                azimuth_deg: -5.0,
                view: "direct".into(),
                ss: 0.9,
                cs: Some(0.1),
                nl: 0.0,
                predicted_pixels: 10,
                target_pixels: 10,
            }],
            design_dir: String::new(),
            render_dir: String::new(),
            error: None,
        }
    }

    #[test]
    fn in_range_records_pass_unchanged() {
        assert_eq!(out_of_range(&record()), None);
        assert_eq!(checked(record()), record());
    }

    #[test]
    fn out_of_range_values_make_error_records_naming_them() {
        type Edit = Box<dyn Fn(&mut BenchRecord)>;
        let cases: Vec<(Edit, &str)> = vec![
            (Box::new(|r| r.ss = 1e308), "ss = 1e308"),
            (Box::new(|r| r.ss = -5.0), "ss = -5e0"),
            (Box::new(|r| r.cs = Some(2.0)), "cs = 2e0"),
            (Box::new(|r| r.time_s = 1e308), "time_s = 1e308"),
            (Box::new(|r| r.time_s = -1.0), "time_s"),
            (
                Box::new(|r| r.design_ss = Some(f64::NAN)),
                "design_ss = NaN",
            ),
            (
                Box::new(|r| r.views[0].elevation_deg = 1e9),
                "views[0].elevation_deg",
            ),
            (Box::new(|r| r.views[0].nl = 1.5), "views[0].nl"),
            (
                Box::new(|r| r.printability.volume_cm3 = f64::INFINITY),
                "volume_cm3",
            ),
            (Box::new(|r| r.peak_rss_bytes = u64::MAX), "peak_rss_bytes"),
        ];
        for (edit, needle) in cases {
            let mut r = record();
            edit(&mut r);
            let e = checked(r).error.unwrap_or_default();
            assert!(
                e.starts_with("invalid record: ") && e.contains(needle),
                "{needle}: {e}"
            );
        }
        // An error record stays as it is.
        let mut failed = record();
        failed.ss = 1e308;
        failed.error = Some("design: out of memory".into());
        assert_eq!(checked(failed.clone()), failed);
    }
}
