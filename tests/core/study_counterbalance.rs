//! Balanced Latin squares: each condition in each position equally often, each ordered adjacent
//! pair equally often (for odd n over the paired squares), and the order a participant gets.

use influence_sim::study::counterbalance::{balanced_latin_square, order};
use influence_sim::study::protocol::Ordering;

#[test]
fn latin_square_is_balanced_for_2_to_6_conditions() {
    for n in 2..=6 {
        let rows = balanced_latin_square(n);
        assert_eq!(rows.len(), if n % 2 == 0 { n } else { 2 * n }, "n = {n}");
        for row in &rows {
            let mut sorted = row.clone();
            sorted.sort();
            assert_eq!(
                sorted,
                (0..n).collect::<Vec<_>>(),
                "n = {n}: {row:?} is not an order"
            );
        }
        let per_position = rows.len() / n;
        for pos in 0..n {
            for c in 0..n {
                let k = rows.iter().filter(|r| r[pos] == c).count();
                assert_eq!(k, per_position, "n = {n}: condition {c} at position {pos}");
            }
        }
        // n rows x (n-1) adjacent pairs over n(n-1) ordered pairs.
        let per_pair = rows.len() * (n - 1) / (n * (n - 1));
        for a in 0..n {
            for b in (0..n).filter(|&b| b != a) {
                let k: usize = rows
                    .iter()
                    .map(|r| r.windows(2).filter(|w| w[0] == a && w[1] == b).count())
                    .sum();
                assert_eq!(k, per_pair, "n = {n}: pair ({a}, {b}) adjacent {k} times");
            }
        }
    }
}

#[test]
fn odd_squares_alone_are_not_balanced_which_is_why_they_are_paired() {
    // The check above would fail on a single 3x3 square: make sure it can fail.
    let rows = &balanced_latin_square(3)[..3];
    let k = |a, b| {
        rows.iter()
            .map(|r: &Vec<usize>| r.windows(2).filter(|w| w[0] == a && w[1] == b).count())
            .sum::<usize>()
    };
    assert!((0..3).any(|a| (0..3).any(|b| a != b && k(a, b) != 1)));
}

#[test]
fn participants_cycle_through_the_rows() {
    let rows = balanced_latin_square(3);
    for p in 0..12u64 {
        assert_eq!(
            order(3, Ordering::LatinSquare, p, 1, "x", 0),
            rows[p as usize % 6]
        );
    }
    assert_eq!(order(4, Ordering::Fixed, 5, 1, "x", 0), vec![0, 1, 2, 3]);
}

#[test]
fn random_order_is_seeded_and_a_permutation() {
    let a = order(6, Ordering::Random, 0, 42, "P01", 0);
    assert_eq!(a, order(6, Ordering::Random, 0, 42, "P01", 0));
    let mut s = a.clone();
    s.sort();
    assert_eq!(s, (0..6).collect::<Vec<_>>());
    let distinct: std::collections::BTreeSet<_> = (0..20)
        .map(|i| order(6, Ordering::Random, 0, 42, &format!("P{i:02}"), 0))
        .collect();
    assert!(
        distinct.len() > 10,
        "random orders barely differ between participants"
    );
}
