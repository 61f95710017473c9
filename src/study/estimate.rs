//! How long a session of a protocol takes, for the launcher: the operator books the room and
//! tells the participant. Driving time is exact (trials end no later than their steps); the
//! time people spend reading and answering is a rule of thumb, stated here.

use super::plan::{Order, Step, block_of, steps};
use super::protocol::{Block, Study};

/// Seconds a participant spends on one text screen, one demographics field, one Likert item.
const READ_S: f64 = 20.0;
const FIELD_S: f64 = 10.0;
const ITEM_S: f64 = 6.0;
/// Seconds a participant takes to choose in a watch-and-choose trial.
const CHOICE_S: f64 = 5.0;

/// The rules of thumb behind an estimate, as `influence-sim check` states them.
pub fn assumptions() -> Vec<String> {
    vec![
        "each trial and practice drive runs its full length (steps x dt), with its countdown"
            .into(),
        format!(
            "a text screen (consent, instructions, a block's or condition's text) takes {READ_S} s"
        ),
        format!("a demographics field takes {FIELD_S} s, a survey item {ITEM_S} s"),
        "a break between conditions takes the protocol's break_between_conditions_s".into(),
        "screening is passed at the first try (each retry adds its note, the instructions and \
         the questions again)"
            .into(),
        "practice to a criterion drives its most drives (trials): an upper bound".into(),
        format!("a watch-and-choose trial's choice takes {CHOICE_S} s"),
    ]
}

/// What the launcher says about a protocol.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Estimate {
    pub recorded_trials: usize,
    pub practice_trials: usize,
    /// Seconds of driving, recorded and practice, at most.
    pub driving_s: f64,
    /// Seconds of the whole session, with countdowns, breaks, texts, forms and surveys.
    pub total_s: f64,
}

/// The launcher's estimate: the sum of [`step_s`] over a session's steps (any participant's
/// order has the same steps), so the operator's remaining time and the launcher agree by
/// construction.
pub fn estimate(study: &Study) -> Estimate {
    let recorded: Vec<&Block> = study.conditions.iter().flat_map(|c| &c.blocks).collect();
    let trials = |bs: &[&Block]| bs.iter().map(|b| b.trials).sum::<usize>();
    let driving = |bs: &[&Block]| {
        bs.iter()
            .map(|b| b.trials as f64 * b.steps as f64 * b.dt)
            .sum::<f64>()
    };
    let practice: Vec<&Block> = study.practice.iter().collect();
    let order = Order::for_participant(study, "P01", study.seed, 0);
    Estimate {
        recorded_trials: trials(&recorded),
        practice_trials: trials(&practice),
        driving_s: driving(&recorded) + driving(&practice),
        total_s: steps(study, &order).iter().map(|s| step_s(study, s)).sum(),
    }
}

/// Expected seconds of one step of a session (a trial at its full length with its countdown):
/// the operator's "expected remaining time" sums it over the steps left, the launcher over all.
pub fn step_s(study: &Study, step: &Step) -> f64 {
    let set = &study.session;
    let trial = |b: &Block, first: bool| {
        let countdown = if set.countdown_every_trial || first {
            set.countdown_s
        } else {
            0.0
        };
        let choice = if b.choose.is_some() { CHOICE_S } else { 0.0 };
        b.steps as f64 * b.dt + countdown + choice
    };
    if step.is_retry() {
        return 0.0;
    }
    match step {
        Step::Screening { .. } => {
            study.screening.as_ref().map_or(0, |s| s.questions.len()) as f64 * FIELD_S
        }
        Step::Demographics => {
            study.demographics.as_ref().map_or(0, |d| d.fields.len()) as f64 * FIELD_S
        }
        Step::Consent | Step::Instructions(_) | Step::Text { .. } => READ_S,
        Step::Practice {
            block, trial: t, ..
        } => trial(&study.practice[*block], *t == 1),
        Step::Trial(slot) => trial(block_of(study, slot), slot.trial_in_block == 1),
        Step::Survey { survey, .. } => study.surveys[*survey].items.len() as f64 * ITEM_S,
        Step::Break { .. } => set.break_between_conditions_s,
        Step::End => 0.0,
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

    #[test]
    fn a_session_estimate_counts_each_kind_of_step() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("study_protocols/driving_study.toml");
        let study = crate::study::protocol::load(&p).unwrap();
        let e = estimate(&study);
        let set = &study.session;
        let blocks = study.conditions.iter().flat_map(|c| &c.blocks);
        let first_countdowns = blocks.count() + study.practice.len();
        let countdowns = if set.countdown_every_trial {
            e.recorded_trials + e.practice_trials
        } else {
            first_countdowns
        };
        let least = e.driving_s
            + countdowns as f64 * set.countdown_s
            + (study.conditions.len() - 1) as f64 * set.break_between_conditions_s;
        // Texts, forms and surveys come on top, at the rates above.
        assert!(e.total_s > least, "{} <= {least}", e.total_s);
        assert!(e.total_s < least + 3600.0, "{}", e.total_s);
    }
}
