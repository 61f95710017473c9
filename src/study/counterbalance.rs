//! Condition orders: balanced Latin squares (Williams designs) by participant number, or a seeded
//! random order (seeded by `crate::seed`).

use super::protocol::{Assignment, Ordering, Study};
use crate::seed::{self, Stream};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// The rows of a balanced Latin square for `n` conditions: every condition appears in every
/// position equally often, and every ordered pair (a, b) appears adjacent equally often. For even
/// n that takes n rows (Williams 1949); for odd n the square and its mirror image, 2n rows.
pub fn balanced_latin_square(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![];
    }
    // First row 0, 1, n-1, 2, n-2, ...; row r adds r mod n.
    let mut first = Vec::with_capacity(n);
    let (mut lo, mut hi) = (0usize, n);
    for j in 0..n {
        let v = if j % 2 == 0 {
            let v = lo;
            lo += 1;
            v
        } else {
            hi -= 1;
            hi
        };
        first.push(v);
    }
    let mut rows: Vec<Vec<usize>> = (0..n)
        .map(|r| first.iter().map(|&c| (c + r) % n).collect())
        .collect();
    if n % 2 == 1 {
        let mirrored: Vec<Vec<usize>> = rows
            .iter()
            .map(|row| row.iter().rev().copied().collect())
            .collect();
        rows.extend(mirrored);
    }
    rows
}

/// The participant's number: the digits at the end of the ID ("P07" -> 7, "s-12" -> 12).
pub fn participant_number(id: &str) -> Option<u64> {
    let digits: String = id
        .chars()
        .rev()
        .take_while(|c| c.is_ascii_digit())
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    if digits.is_empty() {
        None
    } else {
        digits.parse().ok()
    }
}

/// Participant IDs become folder names and CSV values: letters, digits, '-' and '_'.
pub fn validate_participant_id(id: &str) -> Result<(), String> {
    if id.is_empty() {
        return Err("enter a participant ID, e.g. P01".into());
    }
    if id.len() > 40 {
        return Err("the participant ID is longer than 40 characters".into());
    }
    if let Some(c) = id
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '-' || *c == '_'))
    {
        return Err(format!(
            "the participant ID may only use letters, digits, '-' and '_' (found '{c}' in \
             {id:?}), e.g. P01"
        ));
    }
    if !id.starts_with(|c: char| c.is_ascii_alphanumeric()) {
        // "-P1" reads as an option to every other program that gets the folder name.
        return Err(format!(
            "the participant ID must start with a letter or a digit (got {id:?}), e.g. P01"
        ));
    }
    Ok(())
}

/// An order of `n` items for a participant; `row` is the Latin-square row (for
/// `Assignment::NextFreeSlot` the caller picks it with [`next_free_row`]).
pub fn order(
    n: usize,
    how: Ordering,
    row: u64,
    study_seed: u64,
    participant: &str,
    salt: u64,
) -> Vec<usize> {
    match how {
        Ordering::Fixed => (0..n).collect(),
        Ordering::LatinSquare => {
            let rows = balanced_latin_square(n);
            rows[(row % rows.len() as u64) as usize].clone()
        }
        Ordering::Random => {
            let seed = seed::stream(study_seed, participant, Stream::Order, salt);
            let mut v: Vec<usize> = (0..n).collect();
            v.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
            v
        }
    }
}

/// The rows of one counterbalancing cycle: the condition order's square (R_c rows), with block
/// squares the least common multiple of R_c and theirs (R_b), or, with `crossed = true`, R_c
/// times R_b, so that every pair of condition order and block orders comes up once.
pub fn cycle(study: &Study) -> usize {
    let conditions = condition_rows(study);
    let cb = &study.counterbalance;
    if cb.crossed {
        return conditions * block_cycle(study);
    }
    // Uncrossed, both orders follow the row: they repeat together after the least common
    // multiple (a single condition whose blocks are balanced cycles over the block square).
    match cb.blocks {
        crate::study::protocol::Ordering::LatinSquare => lcm(conditions, block_cycle(study)),
        _ => conditions,
    }
}

/// The rows of the condition order's balanced Latin square (R_c), at least 1.
pub fn condition_rows(study: &Study) -> usize {
    balanced_latin_square(study.conditions.len()).len().max(1)
}

/// The least common multiple of the block squares' rows (R_b).
pub fn block_cycle(study: &Study) -> usize {
    study
        .conditions
        .iter()
        .map(|c| balanced_latin_square(c.blocks.len()).len().max(1))
        .fold(1, lcm)
}

/// The least common multiple of `a` and `b` (both at least 1).
pub fn lcm(a: usize, b: usize) -> usize {
    let (mut x, mut y) = (a, b);
    while y != 0 {
        (x, y) = (y, x % y);
    }
    a / x.max(1) * b
}

/// The least used Latin-square row given the rows of completed sessions, lowest on ties.
pub fn next_free_row(n_rows: usize, completed_rows: &[usize]) -> usize {
    (0..n_rows.max(1))
        .min_by_key(|r| completed_rows.iter().filter(|&&c| c == *r).count())
        .unwrap_or(0)
}

/// The Latin-square row of a participant, by the protocol's assignment rule.
pub fn row_for(
    assign: Assignment,
    participant: &str,
    n_rows: usize,
    completed_rows: &[usize],
) -> Result<u64, String> {
    match assign {
        Assignment::ParticipantNumber => participant_number(participant).ok_or_else(|| {
            format!(
                "participant ID '{participant}' has no number at its end, which a Latin-square \
                 design needs to pick the order: use IDs like P07, or set \
                 counterbalance.assign = \"next_free_slot\" or conditions = \"random\""
            )
        }),
        Assignment::NextFreeSlot => Ok(next_free_row(n_rows, completed_rows) as u64),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn participant_numbers() {
        assert_eq!(participant_number("P07"), Some(7));
        assert_eq!(participant_number("s-12"), Some(12));
        assert_eq!(participant_number("anna"), None);
        assert!(validate_participant_id("P 1").is_err());
        assert!(validate_participant_id("").is_err());
        assert!(validate_participant_id("P_01-a").is_ok());
    }

    #[test]
    fn next_free_row_skips_used_rows() {
        assert_eq!(next_free_row(4, &[]), 0);
        assert_eq!(next_free_row(4, &[0, 1]), 2);
        assert_eq!(next_free_row(3, &[0, 1, 2, 1]), 0);
    }
}
