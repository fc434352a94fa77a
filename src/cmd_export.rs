//! `mia export`: a design → a print file (millimetres, z up, standing on the bed), in full
//! colour or quantised to filaments, recorded in the design's `design.json`.

use crate::GlobalArgs;
use anyhow::{bail, Context, Result};
use clap::Args;
use export::{ColourMode, ExportConfig, ExportFormat, PaletteSource, PrinterKind};
use scenes::PrintUnit;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Design folder (written by `mia design`; its design.ply is exported).
    pub design_dir: PathBuf,
    /// 3mf, obj, ply or wrl (default: from the --out extension).
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<String>,
    /// Output file (default: DESIGN_DIR/print/design.FORMAT).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Unit of the file's coordinates: mm (default, what slicers assume) or m.
    #[arg(long, default_value = "mm", value_name = "UNIT")]
    pub units: String,
    /// Quantise the colours to K filaments (CIELAB k-means), painting each triangle.
    #[arg(long, value_name = "K", conflicts_with = "palette")]
    pub filaments: Option<usize>,
    /// Quantise to these filament colours instead: "#RRGGBB,#RRGGBB,…" (extruder 1 first).
    #[arg(long, value_name = "COLOURS")]
    pub palette: Option<String>,
    /// Seed of the k-means palette.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Allow a print of several separate parts (multi-part art).
    #[arg(long)]
    pub allow_parts: bool,
    /// Export a print that would tip over (it will need a base).
    #[arg(long)]
    pub allow_tipping: bool,
    /// Printer kind for the wall check: fdm (default), powder or jet.
    #[arg(long, default_value = "fdm", value_name = "KIND")]
    pub printer: String,
    /// Nozzle diameter, mm (FDM).
    #[arg(long, default_value_t = 0.4, value_name = "MM")]
    pub nozzle: f64,
    /// Print the export summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The export configuration the arguments ask for.
pub fn config(args: &ExportArgs, out: &Path) -> Result<ExportConfig> {
    let mut cfg = ExportConfig {
        format: match &args.format {
            Some(f) => ExportFormat::parse(f)
                .with_context(|| format!("--format `{f}`: expected 3mf, obj, ply or wrl"))?,
            None => ExportFormat::of_path(out)?,
        },
        unit: PrintUnit::parse(&args.units)
            .with_context(|| format!("--units `{}`: expected mm or m", args.units))?,
        ..Default::default()
    };
    if args.format.is_some() && ExportFormat::of_path(out).ok() != Some(cfg.format) {
        bail!(
            "{}: the extension does not match --format {}",
            out.display(),
            cfg.format.name()
        );
    }
    cfg.colours = match (&args.filaments, &args.palette) {
        (Some(k), _) => ColourMode::Filaments(PaletteSource::KMeans(*k)),
        (None, Some(p)) => ColourMode::Filaments(PaletteSource::Fixed(export::parse_palette(p)?)),
        (None, None) => ColourMode::Full,
    };
    cfg.quantise.seed = args.seed;
    cfg.stand.allow_parts = args.allow_parts;
    cfg.stand.allow_tipping = args.allow_tipping;
    cfg.stand.printer = PrinterKind::parse(&args.printer)
        .with_context(|| format!("--printer `{}`: expected fdm, powder or jet", args.printer))?;
    anyhow::ensure!(
        args.nozzle > 0.0 && args.nozzle.is_finite(),
        "--nozzle must be a positive number of millimetres"
    );
    cfg.stand.nozzle_mm = args.nozzle;
    Ok(cfg)
}

pub fn run(global: &GlobalArgs, args: &ExportArgs) -> Result<()> {
    let dir = &args.design_dir;
    anyhow::ensure!(
        dir.join("design.ply").is_file(),
        "{}: not a design folder (no design.ply)",
        dir.display()
    );
    let out = match (&args.out, &args.format) {
        (Some(o), _) => o.clone(),
        (None, f) => dir.join(format!("print/design.{}", f.as_deref().unwrap_or("3mf"))),
    };
    let cfg = config(args, &out)?;
    let summary = export::export_design(dir, &out, &cfg)?;
    export::record_in_design_json(dir, &summary)?;
    for w in &summary.stand.warnings {
        eprintln!("warning: {w}");
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else if !global.quiet {
        print_summary(&summary);
    }
    Ok(())
}

/// The few lines a person reads after an export.
pub fn print_summary(s: &export::ExportSummary) {
    let st = &s.stand;
    println!(
        "wrote {} ({}, {}, z up, base on z = 0): {:.1} × {:.1} × {:.1} mm, {:.2} cm³, {} triangles",
        s.path.display(),
        s.format.name(),
        s.units,
        st.size_mm[0],
        st.size_mm[1],
        st.size_mm[2],
        st.volume_cm3,
        s.triangles
    );
    println!(
        "stands: {} part(s), centre of mass {:.1} mm inside the {:.0} mm² support; thinnest wall {:.2} mm (minimum {:.2}); overhang {:.0} mm²",
        st.parts, st.tipping_margin_mm, st.support_area_mm2, st.thinnest_wall_mm, st.min_wall_mm, st.overhang_area_mm2
    );
    if st.base_flattened_mm > 0.0 {
        println!(
            "flat base: the lowest {:.1} mm flattened onto the bed so that it stands (the file and `mia verify` of it include this)",
            st.base_flattened_mm
        );
    }
    if let Some(f) = &s.filaments {
        println!(
            "filaments ({}): {} — mean ΔE {:.2}, mean |Δrgb| {:.4}, {} triangles split along borders",
            f.source,
            f.palette.join(", "),
            f.mean_delta_e,
            f.mean_abs_rgb,
            f.split_triangles
        );
    }
}
