//! PNG figures like the paper's: a measure vs interaction with standard-error bands per
//! condition (one panel per environment), grouped Likert bars (mean ± s.e.), success-count bars
//! per environment (simulation 2), the survey answers' bars and the robot's belief.
//!
//! [`chart`] holds what every figure shares (also `sim::plots` and the sweep plots), [`figures`]
//! the two kinds of figure, and one file per group of figures draws them from an analysis.

mod beliefs;
pub mod chart;
pub mod figures;
mod measures;
mod questions;

pub use beliefs::beliefs;
pub use chart::*;
pub use figures::*;
pub use measures::write_all;
