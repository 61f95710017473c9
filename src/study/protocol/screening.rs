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

    /// A practice block's criterion: a criterion no drive of the block could meet (more drives
    /// in a row than the block has, too few minutes for them, more progress than the car can
    /// make) is refused, as it would end every participant's practice unmet.
    pub(super) fn criterion(
        &self,
        raw: &Spanned<RawCriterion>,
        block: &Block,
        session: &SessionSettings,
    ) -> V<Criterion> {
        let c = self.criterion_fields(raw, &block.name)?;
        let drive_s = block.steps as f64 * block.dt;
        let top = block.scene.build().human_car.max_speed * drive_s;
        let name = &block.name;
        let at = |v: &Option<Spanned<f64>>| v.as_ref().map_or(raw.span(), |x| x.span());
        let r = raw.get_ref();
        if c.in_a_row > block.trials {
            return Err(self.err(
                r.in_a_row.as_ref().map_or(raw.span(), |x| x.span()),
                format!(
                    "practice '{name}': in_a_row = {} drives, but the block has at most {} \
                     (trials)",
                    c.in_a_row, block.trials
                ),
                "lower in_a_row, or raise the block's trials (its most drives)",
            ));
        }
        // The block is out of time once, at the end of a drive, max_minutes have passed since
        // its first drive began: the drive before the last of a run must end sooner, its
        // countdowns between drives included.
        let countdown = match session.countdown_every_trial {
            true => session.countdown_s,
            false => 0.0,
        };
        let n = c.in_a_row as f64;
        let needed_s = (n - 1.0) * drive_s + (n - 2.0).max(0.0) * countdown;
        if let Some(m) = c.max_minutes
            && m * 60.0 <= needed_s
        {
            let least = ((needed_s / 60.0) * 100.0).floor() / 100.0 + 0.01;
            return Err(self.err(
                at(&r.max_minutes),
                format!(
                    "practice '{name}': max_minutes = {m} ends the block before {} drives of \
                     {drive_s} s in a row could be driven (the drive before the last must end \
                     within it: {needed_s} s with the countdowns between drives)",
                    c.in_a_row
                ),
                format!("allow at least {least:.2} minutes, or lower in_a_row"),
            ));
        }
        // The most a drive can score: the speed term at top speed; the penalties only lower it
        // (a protocol that rewards leaving the road or colliding gets no bound).
        let w = &block.reward;
        let score_top = (w.human_off_road <= 0.0 && w.human_collision <= 0.0)
            .then(|| w.human_speed.max(0.0) * top);
        let bounds = [
            ("score", c.score, &r.score, score_top),
            (
                "lane_progress",
                c.lane_progress,
                &r.lane_progress,
                Some(top),
            ),
        ];
        for (what, bound, v, top) in bounds {
            let Some(top) = top else { continue };
            if let Some(b) = bound
                && b > top
            {
                return Err(self.err(
                    at(v),
                    format!(
                        "practice '{name}': criterion {what} = {b} is more than any drive can \
                         make: at most {top:.1} ({} m/s, the car's top speed, for {drive_s} s{})",
                        block.scene.build().human_car.max_speed,
                        match what {
                            "score" => format!(", x human_speed {}", w.human_speed),
                            _ => String::new(),
                        }
                    ),
                    format!("use at most {top:.1}, or longer drives (steps)"),
                ));
            }
        }
        Ok(c)
    }

    fn criterion_fields(&self, raw: &Spanned<RawCriterion>, block: &str) -> V<Criterion> {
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
