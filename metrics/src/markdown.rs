//! The Markdown form of the paper's tables (`mia tables`, `tables.md`): the cell formats
//! (mean ± CI with the paper's value in brackets), the paired-test tables and the layout.

use crate::stats::MeanCi;
use crate::tables::{TableRow, Tables};
use std::fmt::Write as _;

const MB_PER_GB: f64 = 1e3;

/// The label printed for a config (`Full` is the paper's "AutoMIA" in the main table).
fn display_name(config: &str, main: bool) -> String {
    match config {
        "Full" if main => "AutoMIA (Full)".to_string(),
        "SA" => "SA (shadow art)".to_string(),
        "SAR" => "SAR (shadow art revisited)".to_string(),
        "automia-dual" => "AutoMIA, two colour fields".to_string(),
        c => c.replace('-', "− "),
    }
}

fn fmt_metric(m: Option<MeanCi>, paper: Option<f64>) -> String {
    let ours = match m {
        Some(m) => format!("{:.3} ± {:.3}", m.mean, m.ci95),
        None => "–".to_string(),
    };
    match paper {
        Some(p) => format!("{ours} ({p:.3})"),
        None => ours,
    }
}

fn fmt_time(m: Option<MeanCi>, paper: Option<f64>) -> String {
    let ours = match m {
        Some(m) => format!("{:.1} ± {:.1} s", m.mean, m.ci95),
        None => "–".to_string(),
    };
    match paper {
        Some(p) => format!("{ours} ({p:.0} s)"),
        None => ours,
    }
}

fn fmt_memory(m: Option<MeanCi>, paper_gb: Option<f64>) -> String {
    let ours = match m {
        Some(m) if m.mean >= MB_PER_GB => {
            format!("{:.2} ± {:.2} GB", m.mean / MB_PER_GB, m.ci95 / MB_PER_GB)
        }
        Some(m) => format!("{:.0} ± {:.0} MB", m.mean, m.ci95),
        None => "–".to_string(),
    };
    match paper_gb {
        Some(p) => format!("{ours} ({p:.1} GB)"),
        None => ours,
    }
}

fn fmt_p(p: Option<f64>) -> String {
    match p {
        None => "–".to_string(),
        Some(p) if p < 1e-4 => "< 0.0001".to_string(),
        Some(p) => format!("{p:.4}"),
    }
}

fn table(out: &mut String, head: &str, rows: &[TableRow], main: bool, with_cost: bool) {
    let cost_head = if with_cost { " Time | Memory |" } else { "" };
    let cost_rule = if with_cost { "---|---|" } else { "" };
    let _ = writeln!(
        out,
        "| {head} | n | SL ↑ | NL ↓ | SS nominal ↑ | SS range ↑ | CS ↓ |{cost_head}"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|{cost_rule}");
    for r in rows {
        let p = r.paper;
        let _ = write!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} |",
            display_name(&r.config, main),
            r.n,
            fmt_metric(r.sl, p.map(|p| p.sl)),
            fmt_metric(r.nl, p.map(|p| p.nl)),
            // The paper scores the view a design was made for: its SS sits beside ours there.
            fmt_metric(r.ss_nominal, p.map(|p| p.ss)),
            fmt_metric(r.ss, None),
            fmt_metric(r.cs, p.and_then(|p| p.cs)),
        );
        if with_cost {
            let _ = write!(
                out,
                " {} | {} |",
                fmt_time(r.time_s, p.and_then(|p| p.time_s)),
                fmt_memory(r.peak_rss_mb, p.and_then(|p| p.memory_gb)),
            );
        }
        out.push('\n');
    }
}

fn p_table(out: &mut String, rows: &[TableRow], main: bool) {
    let tested: Vec<&TableRow> = rows.iter().filter(|r| r.p_vs_full.is_some()).collect();
    if tested.is_empty() {
        let _ = writeln!(out, "\nNo paired test: no config shares pairs with Full.");
        return;
    }
    let _ = writeln!(
        out,
        "\nPaired t-test against Full on the pairs both have (two-sided p):\n"
    );
    let _ = writeln!(out, "| Config | p SL | p NL | p SS | p CS |");
    let _ = writeln!(out, "|---|---|---|---|---|");
    for r in tested {
        let p = r.p_vs_full.unwrap_or_default();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            display_name(&r.config, main),
            fmt_p(p.sl),
            fmt_p(p.nl),
            fmt_p(p.ss),
            fmt_p(p.cs)
        );
    }
}

impl Tables {
    /// The tables as Markdown: the main comparison and the ablation in the paper's column
    /// layout with the paper's value in brackets beside ours, the paired tests, and the
    /// per-category breakdown.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "# Benchmark tables\n");
        let _ = writeln!(
            out,
            "{} pairs; {} failed records left out. Each cell: mean ± half width of the 95% \
             confidence interval (Student t) over the pairs, the paper's value in brackets. \
             n: pairs per row. SS nominal: path traced at the centre of the viewing range \
             (the view the paper scores); SS range: mean over the sampled angles. Memory: peak resident memory of the design (the paper's is \
             GPU memory on an RTX 3090).\n",
            self.pairs, self.failed
        );
        let _ = writeln!(out, "## Main comparison\n");
        table(&mut out, "Method", &self.main, true, true);
        p_table(&mut out, &self.main, true);
        let _ = writeln!(out, "\n## Ablation\n");
        table(&mut out, "Config", &self.ablation, false, true);
        p_table(&mut out, &self.ablation, false);
        let _ = writeln!(out, "\n## Per category\n");
        let _ = writeln!(
            out,
            "The bracketed values are the paper's figures over all of Mirror-2D (it gives no \
             per-category breakdown).\n"
        );
        if self.per_category.is_empty() {
            let _ = writeln!(out, "No successful records.");
        }
        for c in &self.per_category {
            let _ = writeln!(out, "### {}\n", c.category);
            table(&mut out, "Config", &c.rows, false, false);
            out.push('\n');
        }
        out
    }
}
