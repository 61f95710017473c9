//! Checking the screening form (`[screening]`, qualifying questions with correct answers) and a
//! practice block's criterion (`[practice.criterion]`): their ranges, defaults and the fix for
//! each refusal.

use super::checks::{V, Validator};
use super::questions::Form;
use super::raw::{RawCriterion, RawScreening};
use super::types::*;
use toml::Spanned;

/// Most retries of a screening, and most minutes of practice: more is not a screening or a
/// practice block any more.
pub const MAX_RETRIES: i64 = 10;
pub const MAX_PRACTICE_MINUTES: f64 = 240.0;

impl Validator<'_> {
    pub(super) fn screening(&self, raw: &Spanned<RawScreening>) -> V<Screening> {
        let r = raw.get_ref();
        self.at_most(&r.questions, limits::LIST, "screening questions")?;
        let (questions, _) = self.questions(&r.questions, "the screening form", Form::Screening)?;
        let scored = questions.iter().filter(|q| q.correct.is_some()).count();
        if scored == 0 {
            return Err(self.err(
                r.questions.span(),
                "no screening question has a correct answer, so nobody could fail or pass",
                "give at least one question correct = ... (an option of a choice, the options \
                 of a multi, a number, or a text)",
            ));
        }
        let pass = match r.pass.as_ref().map(|p| (p, p.get_ref())) {
            None => scored,
            Some((_, toml::Value::String(s))) if s == "all" => scored,
            Some((_, toml::Value::Integer(k))) if (1..=scored as i64).contains(k) => *k as usize,
            Some((p, v)) => {
                return Err(self.err(
                    p.span(),
                    format!(
                        "pass = {v} is not a pass rule for {scored} questions with a correct \
                         answer"
                    ),
                    format!(
                        "write pass = \"all\", or the number of correct answers needed, 1 to \
                         {scored}"
                    ),
                ));
            }
        };
        let retries = match &r.retries {
            None => 0,
            Some(v) if (0..=MAX_RETRIES).contains(v.get_ref()) => *v.get_ref() as u32,
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    format!("retries = {} is out of range", v.get_ref()),
                    format!(
                        "set retries to a whole number from 0 (one try) to {MAX_RETRIES}, e.g. 2"
                    ),
                ));
            }
        };
        let or = |v: &Option<String>, d: &str| {
            v.clone()
                .filter(|s| !s.trim().is_empty())
                .unwrap_or_else(|| d.to_string())
        };
        Ok(Screening {
            title: or(&r.title, "A few questions"),
            questions,
            pass,
            retries,
            retry_text: or(
                &r.retry_text,
                "Some of your answers were not right. The instructions follow again; please \
                 read them, then answer the questions once more.",
            ),
            failed_text: or(
                &r.failed_text,
                "Thank you for your time. From your answers, this study is not a fit, so the \
                 session ends here.",
            ),
        })
    }

    /// A practice block's criterion; `trials` is the block's most drives.
    pub(super) fn criterion(&self, raw: &Spanned<RawCriterion>, block: &str) -> V<Criterion> {
        let c = raw.get_ref();
        let bound = |v: &Option<Spanned<f64>>, what: &str, lo: f64, hi: f64| -> V<Option<f64>> {
            match v {
                None => Ok(None),
                Some(x) if x.get_ref().is_finite() && (lo..=hi).contains(x.get_ref()) => {
                    Ok(Some(*x.get_ref()))
                }
                Some(x) => Err(self.err(
                    x.span(),
                    format!(
                        "practice '{block}': criterion {what} = {} is out of range",
                        x.get_ref()
                    ),
                    format!("set {what} from {lo} to {hi}"),
                )),
            }
        };
        let w = limits::REWARD_WEIGHT * limits::STEPS as f64;
        let score = bound(&c.score, "score", -w, w)?;
        let lane_progress = bound(&c.lane_progress, "lane_progress", 0.0, 1.0e6)?;
        let max_minutes = bound(&c.max_minutes, "max_minutes", 0.1, MAX_PRACTICE_MINUTES)?;
        let no_collision = c.no_collision.unwrap_or(false);
        if score.is_none() && lane_progress.is_none() && !no_collision {
            return Err(self.err(
                raw.span(),
                format!("practice '{block}': the criterion sets nothing to reach"),
                "give score = ..., lane_progress = ... or no_collision = true (or several: a \
                 drive then meets them all)",
            ));
        }
        let in_a_row = self.count(
            c.in_a_row.as_ref(),
            1,
            limits::TRIALS,
            "in_a_row",
            "in_a_row is how many drives in a row must meet the criterion",
        )? as usize;
        Ok(Criterion {
            score,
            lane_progress,
            no_collision,
            in_a_row,
            max_minutes,
            on_fail: c.on_fail.unwrap_or(OnFail::Continue),
            failed_text: c
                .failed_text
                .clone()
                .filter(|s| !s.trim().is_empty())
                .unwrap_or_else(|| {
                    "Thank you for your time. The practice did not reach the level this study \
                     needs, so the session ends here."
                        .into()
                }),
        })
    }
}
