//! The NASA Task Load Index (Hart & Staveland 1988; docs/references.md): six subscales rated
//! on 0-100 sliders in steps of 5 (the paper-and-pencil form's 21 marks), and optionally the 15
//! pairwise comparisons that weight them. A protocol's `type = "tlx"` item becomes these items
//! (`<id>_<subscale>` sliders, `<id>_pair_<a>_<b>` choices), and `analyze` scores them here:
//!
//! - raw TLX = the mean of the six ratings;
//! - weighted TLX = sum(rating x weight) / 15, where a subscale's weight is the number of the
//!   15 pairs in which the participant chose it as the greater source of workload (0 to 5; the
//!   weights sum to 15).
//!
//! Performance runs from Perfect (0) to Failure (100), so that on every subscale a higher
//! rating is more workload. The pairs are shown in a random order of the participant's own
//! ([`shuffle_pairs`]).

use super::protocol::types::{FieldKind, SurveyItem, SurveySpec};
use std::collections::BTreeMap;

/// One subscale: its key (in item ids), name, the standard question and its anchors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Subscale {
    pub key: &'static str,
    pub name: &'static str,
    pub question: &'static str,
    pub left: &'static str,
    pub right: &'static str,
}

/// The six subscales in the order of the original rating sheet.
pub const SUBSCALES: [Subscale; 6] = [
    Subscale {
        key: "mental",
        name: "Mental Demand",
        question: "Mental Demand: How mentally demanding was the task?",
        left: "Very Low",
        right: "Very High",
    },
    Subscale {
        key: "physical",
        name: "Physical Demand",
        question: "Physical Demand: How physically demanding was the task?",
        left: "Very Low",
        right: "Very High",
    },
    Subscale {
        key: "temporal",
        name: "Temporal Demand",
        question: "Temporal Demand: How hurried or rushed was the pace of the task?",
        left: "Very Low",
        right: "Very High",
    },
    Subscale {
        key: "performance",
        name: "Performance",
        question: "Performance: How successful were you in accomplishing what you were asked \
                   to do?",
        left: "Perfect",
        right: "Failure",
    },
    Subscale {
        key: "effort",
        name: "Effort",
        question: "Effort: How hard did you have to work to accomplish your level of \
                   performance?",
        left: "Very Low",
        right: "Very High",
    },
    Subscale {
        key: "frustration",
        name: "Frustration",
        question: "Frustration: How insecure, discouraged, irritated, stressed, and annoyed \
                   were you?",
        left: "Very Low",
        right: "Very High",
    },
];

/// The question of every pairwise comparison.
pub const PAIR_QUESTION: &str =
    "Which of the two was the more important contributor to the workload of the task?";

/// The 15 pairs (indices into [`SUBSCALES`], the first lower).
pub fn pairs() -> Vec<(usize, usize)> {
    (0..6)
        .flat_map(|a| (a + 1..6).map(move |b| (a, b)))
        .collect()
}

pub fn rating_id(block: &str, s: usize) -> String {
    format!("{block}_{}", SUBSCALES[s].key)
}

pub fn pair_id(block: &str, a: usize, b: usize) -> String {
    format!("{block}_pair_{}_{}", SUBSCALES[a].key, SUBSCALES[b].key)
}

/// The items a `type = "tlx"` item with id `block` stands for: the six sliders (0-100, steps
/// of 5), then with `weights` the 15 pairs (a choice between the two subscales' names).
pub fn items(block: &str, weights: bool, optional: bool) -> Vec<SurveyItem> {
    let mut out: Vec<SurveyItem> = SUBSCALES
        .iter()
        .enumerate()
        .map(|(i, s)| SurveyItem {
            id: rating_id(block, i),
            short: Some(s.name.into()),
            text: s.question.into(),
            left: s.left.into(),
            right: s.right.into(),
            optional,
            kind: FieldKind::Slider {
                min: 0.0,
                max: 100.0,
                step: 5.0,
            },
            correct: None,
        })
        .collect();
    if weights {
        out.extend(pairs().into_iter().map(|(a, b)| SurveyItem {
            id: pair_id(block, a, b),
            short: Some(format!("{} vs {}", SUBSCALES[a].name, SUBSCALES[b].name)),
            text: PAIR_QUESTION.into(),
            left: String::new(),
            right: String::new(),
            optional,
            kind: FieldKind::Choice {
                options: vec![SUBSCALES[a].name.into(), SUBSCALES[b].name.into()],
            },
            correct: None,
        }));
    }
    out
}

/// Puts the pairwise comparisons of every weighted TLX block of `spec` in a random order
/// (the original procedure's; within a pair the subscales stay in the sheet's order), where
/// the block's pairs stand; nothing else moves.
pub fn shuffle_pairs(spec: &mut SurveySpec, rng: &mut impl rand::Rng) {
    use rand::seq::SliceRandom;
    for block in spec.tlx.iter().filter(|t| t.weights) {
        let ids: Vec<String> = pairs()
            .into_iter()
            .map(|(a, b)| pair_id(&block.id, a, b))
            .collect();
        let at: Vec<usize> = (0..spec.items.len())
            .filter(|&i| ids.contains(&spec.items[i].id))
            .collect();
        let mut items: Vec<SurveyItem> = at.iter().map(|&i| spec.items[i].clone()).collect();
        items.shuffle(rng);
        for (&i, item) in at.iter().zip(items) {
            spec.items[i] = item;
        }
    }
}

/// One participant's TLX after one condition.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Score {
    /// The six ratings, in [`SUBSCALES`] order.
    pub ratings: [f64; 6],
    /// Mean of the six ratings.
    pub raw: f64,
    /// Times each subscale was chosen in the 15 pairs (None without weights, or when a pair is
    /// unanswered).
    pub weights: Option<[u32; 6]>,
    /// sum(rating x weight) / 15.
    pub weighted: Option<f64>,
}

/// Raw and weighted scores from six ratings and, for each of the 15 [`pairs`] in order, the
/// index of the subscale chosen.
pub fn score(ratings: [f64; 6], chosen: Option<&[usize]>) -> Score {
    let raw = ratings.iter().sum::<f64>() / 6.0;
    let weights = chosen.filter(|c| c.len() == 15).map(|c| {
        let mut w = [0u32; 6];
        for &s in c {
            w[s] += 1;
        }
        w
    });
    let weighted = weights.map(|w| {
        ratings
            .iter()
            .zip(w)
            .map(|(r, w)| r * w as f64)
            .sum::<f64>()
            / 15.0
    });
    Score {
        ratings,
        raw,
        weights,
        weighted,
    }
}

/// The score of one TLX block from one form's answers (item id -> response as logged), or None
/// while a rating is missing or not a number. A pair answered with neither of its subscales'
/// names leaves the weights out.
pub fn score_answers(block: &str, answers: &BTreeMap<String, String>) -> Option<Score> {
    let mut ratings = [0.0; 6];
    for (i, r) in ratings.iter_mut().enumerate() {
        *r = answers.get(&rating_id(block, i))?.trim().parse().ok()?;
    }
    let chosen: Option<Vec<usize>> = pairs()
        .into_iter()
        .map(|(a, b)| {
            let answer = answers.get(&pair_id(block, a, b))?;
            [a, b]
                .into_iter()
                .find(|&s| SUBSCALES[s].name == answer.as_str())
        })
        .collect();
    Some(score(ratings, chosen.as_deref()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fifteen_distinct_pairs() {
        let p = pairs();
        assert_eq!(p.len(), 15);
        let set: std::collections::BTreeSet<_> = p.iter().collect();
        assert_eq!(set.len(), 15);
        assert!(p.iter().all(|(a, b)| a < b && *b < 6));
    }
}
