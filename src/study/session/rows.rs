//! The rows a session writes for its trials and forms: trials.csv rows (from the plan's slot,
//! with the trial's measures), beliefs.csv rows and survey answers.

use super::*;

impl Session {
    /// Appends a submitted form's answers to surveys.csv (durably, before the screen moves on)
    /// and leaves the step.
    pub(super) fn log_answers(
        &mut self,
        answers: Vec<Answer>,
        block: String,
        condition: String,
        condition_position: usize,
    ) -> Result<Response, LogError> {
        let rows = self.survey_rows(answers, block, condition, condition_position);
        self.log.append_surveys(&rows)?;
        self.finish_step()?;
        Ok(Response::Accepted)
    }

    /// A form's answers as surveys.csv rows.
    pub(super) fn survey_rows(
        &self,
        answers: Vec<Answer>,
        block: String,
        condition: String,
        condition_position: usize,
    ) -> Vec<SurveyRow> {
        answers
            .into_iter()
            .map(|a| SurveyRow {
                participant: self.ids.participant.clone(),
                session: self.ids.session.clone(),
                block: block.clone(),
                condition: condition.clone(),
                condition_position,
                item: a.item,
                response: a.response,
                response_time_s: a.response_time_s,
            })
            .collect()
    }

    /// events.log's detail of a watch-and-choose trial's `choice_shown` (`chosen` is `None`) and
    /// `choice` lines: "trial:N attempt A", then "pass (pass) after 1.25 s".
    pub(super) fn choice_detail(&self, chosen: Option<(usize, f64)>) -> String {
        let Phase::Trial(run) = &self.phase else {
            return String::new();
        };
        let slot = run.slot.map_or(0, |s| s.trial_overall);
        let head = super::super::resume::trial_start_detail(slot, run.attempt);
        let option = chosen.and_then(|(i, rt)| {
            let o = run.block.choose.as_ref()?.options.get(i)?;
            Some(format!(
                ": {} ({}) after {rt:.3} s",
                o.id,
                o.manoeuvre.as_str()
            ))
        });
        format!("{head}{}", option.unwrap_or_default())
    }

    /// A trials.csv row that says which trial it is (measures zero).
    pub(super) fn slot_row(
        &self,
        block: &Block,
        slot: &TrialSlot,
        seed: u64,
        attempt: u32,
        status: Status,
    ) -> TrialRow {
        TrialRow {
            participant: self.ids.participant.clone(),
            session: self.ids.session.clone(),
            block: block.name.clone(),
            condition: block.condition.clone(),
            environment: block.scene.name().into(),
            trial_in_block: slot.trial_in_block,
            trial_overall: slot.trial_overall,
            seed,
            status,
            robot_ahead_at_end: Some(false),
            planner: block
                .planner
                .as_ref()
                .map_or("none".into(), |p| p.name.clone()),
            condition_position: slot.condition_position,
            block_position: slot.block_position,
            attempt,
            dt: block.dt,
            steps: block.steps,
            ..TrialRow::default()
        }
    }

    /// The row of the trial `run` as it stands.
    pub(super) fn trial_row(
        &self,
        run: &TrialRun,
        status: Status,
        reason: &str,
        tick_file: String,
    ) -> TrialRow {
        let slot = run.slot.expect("recorded trial");
        let m = run.measures();
        let events = run.events();
        let chosen = run.chosen_option();
        TrialRow {
            choice: chosen.map_or(String::new(), |o| o.id.clone()),
            chose_pass: chosen.map(|o| o.manoeuvre == crate::study::protocol::Manoeuvre::Pass),
            choice_time_s: run.choice.and_then(|c| c.chosen).map(|(_, rt)| rt),
            ticks: m.ticks,
            lane_progress: m.lane_progress,
            collisions: m.collisions,
            robot_reward: m.robot_reward,
            human_score: m.human_score,
            min_distance: m.min_distance,
            off_road_ticks: m.off_road_ticks,
            planner_overruns: run.overruns(),
            robot_first: events.robot_first,
            robot_ahead_at_end: Some(events.robot_ahead_at_end),
            abort_reason: reason.into(),
            tick_file,
            end_reason: run.end().map_or("", TrialEnd::as_str).into(),
            ..self.slot_row(&run.block, &slot, run.seed, run.attempt, status)
        }
    }

    pub(super) fn finish_trial(&mut self) -> Result<(), LogError> {
        let Phase::Trial(run) = &self.phase else {
            return Ok(());
        };
        if run.practice {
            return self.finish_practice();
        }
        let slot = run.slot.expect("recorded trial");
        let file = format!("{}/trial_{:03}.csv", log::TICKS, slot.trial_overall);
        self.log.write_ticks(&file, run.ticks())?;
        let row = self.trial_row(run, Status::Completed, "", file);
        self.log_belief(&row)?;
        self.log.append_trial(&row)?;
        if row.planner_overruns > 0 {
            self.log.event(
                self.now,
                "planner_overruns",
                &format!(
                    "trial {} count {}",
                    slot.trial_overall, row.planner_overruns
                ),
            )?;
        }
        self.histories
            .entry(row.block.clone())
            .or_default()
            .push(row.events());
        self.tick_files
            .entry(row.block.clone())
            .or_default()
            .push(row.tick_file.clone());
        self.finish_step()
    }

    /// Appends the robot's belief at the end of the attempt of `row` to beliefs.csv, before the
    /// row itself (the row is what says the attempt was logged, as for its tick file). A
    /// threaded planner that does not answer within [`BELIEF_WAIT`] leaves a `belief_missing`
    /// event instead.
    pub(super) fn log_belief(&mut self, row: &TrialRow) -> Result<(), LogError> {
        let Phase::Trial(run) = &mut self.phase else {
            return Ok(());
        };
        if !self.log.keeps_beliefs() || !run.robot_present {
            return Ok(());
        }
        match run.trial.final_belief(BELIEF_WAIT) {
            Some(belief) if belief.is_empty() => Ok(()),
            Some(belief) => self.log.append_beliefs(&BeliefRow::of(row, &belief)),
            None => self.log.event(
                self.now,
                "belief_missing",
                &format!(
                    "trial {} attempt {}: the planner did not give its belief within {} s",
                    row.trial_overall,
                    row.attempt,
                    BELIEF_WAIT.as_secs_f64()
                ),
            ),
        }
    }

    /// Logs the trial in progress as aborted (its tick file and row).
    pub(super) fn abort_trial(&mut self, reason: &str) -> Result<(), LogError> {
        let Phase::Trial(run) = &self.phase else {
            return Ok(());
        };
        let Some(slot) = run.slot else {
            return self.abort_practice(reason);
        };
        let file = format!(
            "{}/trial_{:03}_aborted_{}.csv",
            log::TICKS,
            slot.trial_overall,
            run.attempt
        );
        self.log.write_ticks(&file, run.ticks())?;
        let row = self.trial_row(run, Status::Aborted, reason, file);
        self.log_belief(&row)?;
        self.log.append_trial(&row)?;
        self.attempts.insert(slot.trial_overall, row.attempt);
        Ok(())
    }
}
