//! reports: static, offline HTML quality reports of bench runs (tables, SVG plots, a gallery
//! with error maps, printability, run metadata), the nightly history and its regression check.
//!
//! Entry points: [`write_report`] (`mia report`, `mia nightly`, `mia demo`),
//! [`history::append`], [`history::load`], [`history::detect_regressions`].
//!
//! Modules are private unless callers use them as a namespace; this file is the table of
//! contents.
//! - `config`: [`ReportConfig`] (TOML settings; the metrics' thresholds come from
//!   `metrics::MetricsConfig`), [`RegressionConfig`].
//! - `error`: [`ReportError`].
//! - `report`: the report's assembly and files ([`write_report`] and variants).
//! - `summary`: the tables, printability, failures, regressions and metadata sections.
//! - `figures` (which plots, from which records) and `plots` (SVG line and distribution plots).
//! - `gallery` (the plan and layout of the image gallery) and `gallery_jobs` (copying images,
//!   writing error maps, placeholders).
//! - [`images`]: image loading, thumbnails, masks (segmentation and AOVs through `formats`)
//!   and error maps (numbers through `metrics`).
//! - [`history`]: the nightly history file and the regression check.
//! - `meta`: [`RunMeta`], the run's metadata. `html`, `page`: escaping, tables, the page shell.
//! - `xml`: a well-formedness check of the HTML and SVG written ([`check_well_formed`]).
//! - [`synthetic`]: synthetic bench folders for tests of the report and its commands.

mod config;
mod error;
mod figures;
mod gallery;
mod gallery_jobs;
// Public namespaces: callers write `history::append`, `history::load` (names that need the
// module beside them), `images::load` and `synthetic::write_bench` (test fixtures).
pub mod history;
mod html;
pub mod images;
mod meta;
mod page;
mod plots;
mod report;
mod summary;
pub mod synthetic;
mod xml;

pub use config::{ConfigError, RegressionConfig, ReportConfig};
pub use error::ReportError;
pub use figures::record_figures;
pub use history::{HistoryEntry, Regression};
pub use meta::{iso_from_unix, utc_now_iso, RunMeta};
pub use report::{write_report, write_report_from, write_report_with, ReportSummary};
pub use xml::{check_well_formed, Element, XmlError};
