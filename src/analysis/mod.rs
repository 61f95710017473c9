//! Statistics (paired t, Wilcoxon signed-rank, RM-ANOVA, Bonferroni) and plots.
