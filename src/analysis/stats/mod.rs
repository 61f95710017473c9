//! The paper's statistical tests, each checked against SciPy / pingouin reference values in
//! `tests/core/analysis_stats.rs`.

pub mod bonferroni;
mod checks;
pub mod decay;
pub mod describe;
pub mod friedman;
pub mod power;
pub mod rank;
pub mod rm_anova;
pub mod rm_anova2;
pub mod ttest;
pub mod wilcoxon;

pub use bonferroni::{PairwiseT, bonferroni, pairwise_paired_t};
pub use checks::StatsError;
pub use decay::{FirstLast, first_vs_last};
pub use describe::{Describe, describe, mean, sd, se};
pub use friedman::{Friedman, friedman};
pub use power::{PowerPlan, cohens_f, paired_t_power, rm_anova_power};
pub use rm_anova::{RmAnova, Sphericity, rm_anova};
pub use rm_anova2::{TwoWay, rm_anova_two_way};
pub use ttest::{TTest, one_sample_t, paired_t};
pub use wilcoxon::{Wilcoxon, WilcoxonMethod, wilcoxon_one_sample, wilcoxon_signed_rank};
