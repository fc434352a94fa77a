//! reports: static, offline HTML quality reports of bench runs (tables, SVG plots, a gallery
//! with error maps, printability, run metadata), the nightly history and its regression check.
//!
//! Entry points: [`write_report`] (`mia report`, `mia nightly`, `mia demo`),
//! [`history::append`], [`history::load`], [`history::detect_regressions`].
pub mod config;
pub mod error;
pub mod figures;
pub mod gallery;
pub mod history;
pub mod html;
pub mod images;
pub mod meta;
pub mod page;
pub mod plots;
pub mod report;
pub mod summary;
pub mod synthetic;
pub mod xml;

pub use config::{RegressionConfig, ReportConfig};
pub use error::ReportError;
pub use history::{HistoryEntry, Regression};
pub use meta::RunMeta;
pub use report::{write_report, write_report_from, write_report_with, ReportSummary};
