//! What every test checks of its data before computing, and the error it gives when the data
//! cannot be used.

/// Why a test could not be computed on the data it was given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    #[error("{test} needs at least {need} observations, got {got}")]
    TooFew {
        test: &'static str,
        need: usize,
        got: usize,
    },
    #[error("{test}: paired samples differ in length ({a} vs {b})")]
    Unpaired {
        test: &'static str,
        a: usize,
        b: usize,
    },
    #[error("{test}: all differences are zero (no variance); the test is undefined")]
    NoVariance { test: &'static str },
    #[error("{test}: rows have different numbers of conditions")]
    Ragged { test: &'static str },
    #[error("{test}: a value is not finite")]
    NotFinite { test: &'static str },
}

pub(super) fn check_finite(test: &'static str, xs: &[f64]) -> Result<(), StatsError> {
    if xs.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(StatsError::NotFinite { test })
    }
}

/// Checks a subject x condition matrix (`data[i][j]`: subject i under condition j): rectangular,
/// finite, at least 2 x 2. Returns (subjects, conditions).
pub(super) fn check_matrix(
    test: &'static str,
    data: &[Vec<f64>],
) -> Result<(usize, usize), StatsError> {
    let n = data.len();
    let k = data.first().map_or(0, Vec::len);
    if data.iter().any(|row| row.len() != k) {
        return Err(StatsError::Ragged { test });
    }
    for row in data {
        check_finite(test, row)?;
    }
    if n < 2 || k < 2 {
        return Err(StatsError::TooFew {
            test,
            need: 2,
            got: n.min(k),
        });
    }
    Ok((n, k))
}

pub(super) fn check_paired(test: &'static str, x: &[f64], y: &[f64]) -> Result<(), StatsError> {
    if x.len() != y.len() {
        return Err(StatsError::Unpaired {
            test,
            a: x.len(),
            b: y.len(),
        });
    }
    check_finite(test, x)?;
    check_finite(test, y)
}
