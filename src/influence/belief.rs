//! Weighted particle beliefs with Bayesian update, low-variance resampling and reinvigoration.
