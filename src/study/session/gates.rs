//! The two steps that decide what comes next: the screening form (passed: its retries are
//! skipped; failed: the retry, or the session ends screened out) and a practice block with a
//! criterion (met, or out of drives or minutes: the block's other drives are skipped; not met
//! with `on_fail = "end"`: the session ends screened out). Each decision is made from what the
//! files hold (surveys.csv, practice.csv), so a resume after a kill between the answers and the
//! decision makes it again, the same way ([`Session::settle`]).

use super::*;
use crate::study::log::{PracticeRow, Status};
use crate::study::protocol::{OnFail, SCREENING};

impl Session {
    /// Logs try `attempt` of the screening form and decides.
    pub(super) fn submit_screening(&mut self, attempt: u32) -> Result<Response, LogError> {
        let Phase::Survey(form) = &mut self.phase else {
            return Ok(Response::Ignored);
        };
        let answers = match form.submit() {
            Ok(a) => a,
            Err(e) => return Ok(Response::Rejected(e.to_string())),
        };
        let rows = self.survey_rows(answers, SCREENING.into(), String::new(), attempt as usize);
        self.log.append_surveys(&rows)?;
        let given: Vec<(String, String)> = rows.into_iter().map(|r| (r.item, r.response)).collect();
        self.decide_screening(attempt, &given)?;
        Ok(Response::Accepted)
    }

    /// With the cursor on try `attempt`: passed, the retries after it are skipped; failed with a
    /// retry left, the retry follows; failed on the last try, the participant is screened out.
    fn decide_screening(
        &mut self,
        attempt: u32,
        given: &[(String, String)],
    ) -> Result<(), LogError> {
        let s = self
            .study
            .screening
            .clone()
            .expect("a screening step has a screening");
        let (right, wrong) = s.score(given);
        let wrong = match wrong.is_empty() {
            true => String::new(),
            false => format!("; wrong: {}", wrong.join(", ")),
        };
        let detail = format!(
            "try {attempt}: {right} of {} right, {} needed{wrong}",
            s.scored(),
            s.pass
        );
        if right >= s.pass {
            self.finish_step_skipping(Some(("screening_passed", detail)), Step::is_retry)
        } else if attempt > s.retries {
            self.screen_out(&detail, s.failed_text)
        } else {
            self.finish_step_skipping(Some(("screening_failed", detail)), |_| false)
        }
    }

    /// Ends the session early (a failed screening, practice short of its criterion): logged
    /// `screened_out`, over, not resumable, using no counterbalancing slot.
    fn screen_out(&mut self, detail: &str, text: String) -> Result<(), LogError> {
        self.log.event(self.now, "screened_out", detail)?;
        self.phase = Phase::ScreenedOut(text);
        Ok(())
    }

    /// Logs the practice drive just finished in practice.csv and decides what follows.
    pub(super) fn finish_practice(&mut self) -> Result<(), LogError> {
        let Phase::Trial(run) = &self.phase else {
            return Ok(());
        };
        let (block, drive, score) = (
            run.block.clone(),
            run.trial_in_block,
            run.measures().human_score,
        );
        self.log.event(
            self.now,
            "practice_done",
            &format!("{} trial {drive} score {score}", block.name),
        )?;
        self.log_practice(Status::Completed, "")?;
        self.decide_practice(&block)
    }

    /// The practice drive in progress stopped by the operator (`redo`, `skip`, `quit`): its row
    /// says so; a skipped one is then decided on as a drive that missed the criterion.
    pub(super) fn abort_practice(&mut self, reason: &str) -> Result<(), LogError> {
        let Phase::Trial(run) = &self.phase else {
            return Ok(());
        };
        if run.ticks().len() <= 1 && reason != "skip" {
            return Ok(()); // not begun, and driven again: nothing to record
        }
        self.log_practice(Status::Aborted, reason)
    }

    /// Appends the row of the practice drive on screen.
    fn log_practice(&mut self, status: Status, reason: &str) -> Result<(), LogError> {
        let Phase::Trial(run) = &self.phase else {
            return Ok(());
        };
        let m = *run.measures();
        let block = &run.block;
        let counts = status == Status::Completed || reason == "skip";
        let met = block
            .criterion
            .as_ref()
            .filter(|_| counts)
            .map(|c| status == Status::Completed && c.met(&m));
        let streak = self.streak(&block.name);
        let row = PracticeRow {
            participant: self.ids.participant.clone(),
            session: self.ids.session.clone(),
            block: block.name.clone(),
            environment: block.scene.name().into(),
            drive: run.trial_in_block,
            status,
            abort_reason: reason.into(),
            seed: run.seed,
            ticks: m.ticks,
            human_score: m.human_score,
            lane_progress: m.lane_progress,
            collisions: m.collisions,
            off_road_ticks: m.off_road_ticks,
            start_s: run.started_s.unwrap_or(self.now),
            end_s: self.now,
            criterion_met: met,
            in_a_row: met.map(|met| if met { streak + 1 } else { 0 }),
        };
        self.log.append_practice(&row)?;
        self.practice.push(row);
        Ok(())
    }

    /// Drives in a row of practice block `block` that met its criterion, up to its last drive
    /// (a redone or quit attempt is driven again and does not count; a skipped drive breaks the
    /// run).
    pub(super) fn streak(&self, block: &str) -> usize {
        self.practice
            .iter()
            .rev()
            .filter(|r| r.block == block && r.criterion_met.is_some())
            .take_while(|r| r.criterion_met == Some(true))
            .count()
    }

    /// With the cursor on the block's drive just logged: the criterion met, or the block out of
    /// drives or minutes, ends the block; else the next drive follows.
    pub(super) fn decide_practice(&mut self, block: &Block) -> Result<(), LogError> {
        let Some(c) = block.criterion.clone() else {
            return self.finish_step();
        };
        let Some(Step::Practice {
            block: index,
            trial: drive,
            ..
        }) = self.steps.get(self.cursor).cloned()
        else {
            return self.finish_step();
        };
        let this_block =
            move |st: &Step| matches!(st, Step::Practice { block, .. } if *block == index);
        let rows: Vec<&PracticeRow> = self
            .practice
            .iter()
            .filter(|r| r.block == block.name)
            .collect();
        let drives = drive;
        let minutes = match (rows.first(), rows.last()) {
            (Some(first), Some(last)) => (last.end_s - first.start_s) / 60.0,
            _ => 0.0,
        };
        let streak = self.streak(&block.name);
        let detail = |what: String| {
            format!(
                "{} after {drives} drives ({minutes:.1} minutes): {what}",
                block.name
            )
        };
        if streak >= c.in_a_row {
            let d = detail(format!("met: {}", c.rule()));
            return self.finish_step_skipping(Some(("practice_criterion_met", d)), this_block);
        }
        let out_of_time = c.max_minutes.is_some_and(|m| minutes >= m);
        if drives < block.trials && !out_of_time {
            return self.finish_step();
        }
        let d = detail(format!("not met: {}", c.rule()));
        match c.on_fail {
            OnFail::Continue => {
                self.finish_step_skipping(Some(("practice_criterion_not_met", d)), this_block)
            }
            OnFail::End => self.screen_out(&format!("practice {d}"), c.failed_text),
        }
    }

    /// On resume: a screening try or a criterion's practice drive whose answers or row were
    /// logged, but whose decision a kill cut off (no `step_done`: the decision and the steps it
    /// finishes are one write), is decided again from the files.
    /// Returns whether it decided (and so entered the step that follows).
    pub(super) fn settle(&mut self) -> anyhow::Result<bool> {
        let Some(prev) = self.cursor.checked_sub(1) else {
            return Ok(false);
        };
        let step = self.steps[prev].clone();
        let key = step.key(&self.study);
        let logged = log::read_events(&self.log.dir)?
            .iter()
            .any(|e| (e.kind == "step_done" || e.kind == "step_skipped") && e.detail == key);
        if logged {
            return Ok(false);
        }
        match step {
            Step::Screening { attempt } => {
                let given: Vec<(String, String)> = log::read_surveys(&self.log.dir)?
                    .into_iter()
                    .filter(|r| r.block == SCREENING && r.condition_position == attempt as usize)
                    .map(|r| (r.item, r.response))
                    .collect();
                self.cursor = prev;
                self.decide_screening(attempt, &given)?;
                Ok(true)
            }
            Step::Practice { block, .. } if self.study.practice[block].criterion.is_some() => {
                self.cursor = prev;
                let b = self.study.practice[block].clone();
                self.decide_practice(&b)?;
                Ok(true)
            }
            _ => Ok(false),
        }
    }
}
