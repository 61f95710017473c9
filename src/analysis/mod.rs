//! Statistics (paired t, Wilcoxon signed-rank, RM-ANOVA, Bonferroni, Friedman), the paper-style
//! report and the plots behind `influence-sim analyze`.
//!
//! The statistics live in [`stats`] and are written once; distributions come from statrs. The
//! rest is the pipeline: [`table`] loads the tidy CSVs, [`analyze`] runs the tests per
//! environment and measure, [`report`] writes them the way a paper does and [`plots`] draws the
//! figures.

pub mod analyze;
pub mod apa;
pub mod beliefs;
pub mod compare;
pub mod csv_out;
pub mod demographics;
pub mod design;
pub mod glyphs;
pub mod plots;
pub mod power;
pub mod questions;
pub mod report;
mod report_questions;
pub mod results;
pub mod sources;
pub mod stats;
pub mod table;
pub mod vector;
