//! `mia eval`: SS, CS, NL, SL and printability of a design's path-traced renders.

use crate::GlobalArgs;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Design folder written by `mia design` (design.json, design.ply).
    #[arg(long)]
    pub design: PathBuf,
    /// Render folder written by `mia render` for that design (render.json, EXRs).
    #[arg(long)]
    pub renders: PathBuf,
    /// Print the metrics as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Where to write metrics.json (default: inside the render folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(global: &GlobalArgs, args: &EvalArgs) -> Result<()> {
    let ev = pipeline::eval::evaluate_design(&args.design, &args.renders)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.renders.join("metrics.json"));
    pipeline::write_json_atomic(&out, &ev)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&ev)?);
    } else if !global.quiet {
        print!("{}", ev.table());
        println!("wrote {}", out.display());
    }
    Ok(())
}
