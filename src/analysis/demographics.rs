//! The demographics form, summarised the way a paper's "Participants" paragraph reports it: a
//! number as mean ± s.d. over participants, a choice or text as counts per answer.

use super::table::Demographic;
use serde::Serialize;
use std::collections::BTreeMap;

/// One field of the form over all participants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DemographicItem {
    pub item: String,
    /// Participants who answered.
    pub n: usize,
    /// Mean and s.d. when every answer is a number.
    pub mean: Option<f64>,
    pub sd: Option<f64>,
    /// How many gave each answer, when not every answer is a number.
    pub counts: Vec<(String, usize)>,
}

/// One answer per participant and field (a participant's later session wins), fields in the
/// order they first appear.
pub fn summarise(rows: &[Demographic]) -> Vec<DemographicItem> {
    let mut order: Vec<&str> = Vec::new();
    let mut answers: BTreeMap<(&str, &str), &str> = BTreeMap::new();
    let multi: std::collections::BTreeSet<&str> = rows
        .iter()
        .filter(|r| r.multi)
        .map(|r| r.item.as_str())
        .collect();
    for r in rows {
        if !order.contains(&r.item.as_str()) {
            order.push(&r.item);
        }
        answers.insert((&r.item, &r.subject), &r.response);
    }
    order
        .into_iter()
        .map(|item| {
            let given: Vec<&str> = answers
                .iter()
                .filter(|((i, _), v)| *i == item && !v.trim().is_empty())
                .map(|(_, v)| *v)
                .collect();
            if multi.contains(item) {
                return summarise_multi(item, &given);
            }
            summarise_item(item, &given)
        })
        .collect()
}

/// A several-of-several field: how many participants chose each option (n = participants).
fn summarise_multi(item: &str, given: &[&str]) -> DemographicItem {
    let mut c: BTreeMap<&str, usize> = BTreeMap::new();
    for o in given
        .iter()
        .flat_map(|v| v.split(crate::study::protocol::MULTI_SEPARATOR))
    {
        *c.entry(o.trim()).or_default() += 1;
    }
    DemographicItem {
        item: item.to_string(),
        n: given.len(),
        mean: None,
        sd: None,
        counts: c.into_iter().map(|(k, n)| (k.to_string(), n)).collect(),
    }
}

fn summarise_item(item: &str, given: &[&str]) -> DemographicItem {
    let numbers: Option<Vec<f64>> = given
        .iter()
        .map(|v| v.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect();
    let (mean, sd, counts) = match numbers {
        Some(xs) if !xs.is_empty() => (
            Some(super::stats::mean(&xs)),
            (xs.len() > 1).then(|| super::stats::sd(&xs)),
            Vec::new(),
        ),
        _ => {
            let mut c: BTreeMap<&str, usize> = BTreeMap::new();
            for v in given {
                *c.entry(v.trim()).or_default() += 1;
            }
            let counts = c.into_iter().map(|(k, n)| (k.to_string(), n)).collect();
            (None, None, counts)
        }
    };
    DemographicItem {
        item: item.to_string(),
        n: given.len(),
        mean,
        sd,
        counts,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(subject: &str, item: &str, response: &str) -> Demographic {
        Demographic {
            subject: subject.into(),
            item: item.into(),
            response: response.into(),
            multi: false,
        }
    }

    #[test]
    fn numbers_get_mean_and_sd_choices_get_counts() {
        let rows = [
            row("P1", "age", "20"),
            row("P1", "gender", "male"),
            row("P2", "age", "30"),
            row("P2", "gender", "female"),
            row("P3", "age", "31"),
            row("P3", "gender", "male"),
            // P3's second session replaces the first answer.
            row("P3", "age", "40"),
        ];
        let s = summarise(&rows);
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].item.as_str(), s[0].n), ("age", 3));
        assert_eq!(s[0].mean, Some(30.0));
        // R: sd(c(20, 30, 40)) = 10
        assert!((s[0].sd.unwrap() - 10.0).abs() < 1e-12);
        assert!(s[0].counts.is_empty());
        assert_eq!(s[1].mean, None);
        assert_eq!(
            s[1].counts,
            vec![("female".to_string(), 1), ("male".to_string(), 2)]
        );
    }

    #[test]
    fn a_several_of_several_field_counts_each_option() {
        let multi = |subject: &str, response: &str| Demographic {
            multi: true,
            ..row(subject, "drives", response)
        };
        let s = summarise(&[multi("a", "Car|Bicycle"), multi("b", "Car"), multi("c", "")]);
        assert_eq!(s[0].n, 2, "participants who answered");
        assert_eq!(
            s[0].counts,
            vec![("Bicycle".to_string(), 1), ("Car".to_string(), 2)]
        );
    }
}
