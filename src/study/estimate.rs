//! How long a session of a protocol takes, for the launcher: the operator books the room and
//! tells the participant. Driving time is exact (trials end no later than their steps); the
//! time people spend reading and answering is a rule of thumb, stated here.

use super::protocol::{Block, Study};

/// Seconds a participant spends on one text screen, one demographics field, one Likert item.
const READ_S: f64 = 20.0;
const FIELD_S: f64 = 10.0;
const ITEM_S: f64 = 6.0;

/// What the launcher says about a protocol.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    pub recorded_trials: usize,
    pub practice_trials: usize,
    /// Seconds of driving, recorded and practice, at most.
    pub driving_s: f64,
    /// Seconds of the whole session, with countdowns, breaks, texts, forms and surveys.
    pub total_s: f64,
}

pub fn estimate(study: &Study) -> Estimate {
    let blocks: Vec<&Block> = study.conditions.iter().flat_map(|c| &c.blocks).collect();
    let trials = |bs: &[&Block]| bs.iter().map(|b| b.trials).sum::<usize>();
    let driving = |bs: &[&Block]| {
        bs.iter()
            .map(|b| b.trials as f64 * b.steps as f64 * b.dt)
            .sum::<f64>()
    };
    let practice: Vec<&Block> = study.practice.iter().collect();
    let all: Vec<&Block> = blocks.iter().chain(practice.iter()).copied().collect();
    let set = &study.session;
    let countdowns = if set.countdown_every_trial {
        trials(&all)
    } else {
        all.len()
    } as f64
        * set.countdown_s;
    let breaks = study.conditions.len().saturating_sub(1) as f64 * set.break_between_conditions_s;
    let texts = study.instructions.len()
        + usize::from(study.consent.is_some())
        + all.iter().filter(|b| !b.text.is_empty()).count()
        + study
            .conditions
            .iter()
            .filter(|c| !c.text.is_empty())
            .count();
    let fields = study.demographics.as_ref().map_or(0, |d| d.fields.len());
    let items: usize = study
        .conditions
        .iter()
        .filter_map(|c| c.survey)
        .map(|i| study.surveys[i].items.len())
        .sum();
    let driving_s = driving(&all);
    Estimate {
        recorded_trials: trials(&blocks),
        practice_trials: trials(&practice),
        driving_s,
        total_s: driving_s
            + countdowns
            + breaks
            + texts as f64 * READ_S
            + fields as f64 * FIELD_S
            + items as f64 * ITEM_S,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_demo_protocol_takes_about_ten_minutes() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("study_protocols/demo.toml");
        let study = crate::study::protocol::load(&p).unwrap();
        let e = estimate(&study);
        assert_eq!(e.recorded_trials, 12);
        // 12 trials of 10 s, one minute of practice.
        assert!((e.driving_s - 180.0).abs() < 1e-9, "{}", e.driving_s);
        // Plus 3 s countdowns, a 10 s break, two surveys of two items, a form and texts.
        assert!(
            e.total_s > e.driving_s + 12.0 * 3.0 && e.total_s < 600.0,
            "{}",
            e.total_s
        );
    }
}
