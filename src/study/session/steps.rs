//! Moving through the plan's steps: entering the next one (its form, text, break or trial,
//! with the countdown a resume or a block's start asks for) and finishing the current one.

use super::*;

impl Session {
    /// Marks the current step done in events.log and enters the next one.
    pub(super) fn finish_step(&mut self) -> Result<(), LogError> {
        self.finish_step_skipping(None, |_| false)
    }

    /// [`Session::finish_step`] after the decision `decided` (an event: a screening passed, a
    /// practice criterion met), passing over the steps right after it that `skip` names (the
    /// passed screening's retries, the block's other drives), each logged `step_skipped` so
    /// that a resume passes over them too. The lines go to events.log in one write, so a kill
    /// leaves the decision whole or not made.
    pub(super) fn finish_step_skipping(
        &mut self,
        decided: Option<(&str, String)>,
        skip: impl Fn(&Step) -> bool,
    ) -> Result<(), LogError> {
        let mut lines: Vec<(&str, String)> = decided.into_iter().collect();
        lines.push(("step_done", self.step_key()));
        self.cursor += 1;
        while let Some(step) = self.steps.get(self.cursor)
            && skip(step)
        {
            lines.push(("step_skipped", step.key(&self.study)));
            self.cursor += 1;
        }
        self.log.events(self.now, &lines)?;
        self.enter_step();
        if matches!(self.phase, Phase::End) {
            self.log.event(self.now, "session_complete", "")?;
        }
        Ok(())
    }

    /// Sets up the phase of the step at the cursor.
    pub(super) fn enter_step(&mut self) {
        let now = self.now;
        let Some(step) = self.steps.get(self.cursor).cloned() else {
            self.phase = Phase::End;
            return;
        };
        self.phase = match step {
            Step::Consent => Phase::Consent,
            Step::Demographics => match &self.study.demographics {
                Some(d) => Phase::Demographics(DemographicsForm::demographics(d, now)),
                None => Phase::Text {
                    title: String::new(),
                    text: String::new(),
                },
            },
            Step::Screening { .. } => {
                let spec = self.study.screening.as_ref().map(|s| s.as_survey());
                match spec {
                    Some(spec) => Phase::Survey(SurveyForm::new(spec, String::new(), now)),
                    None => Phase::Stopped("the plan has a screening the protocol lacks".into()),
                }
            }
            Step::Instructions(i) => {
                let ins = &self.study.instructions[i];
                Phase::Text {
                    title: ins.title.clone(),
                    text: ins.text.clone(),
                }
            }
            Step::Text { title, text, .. } => Phase::Text { title, text },
            Step::Practice {
                block,
                trial,
                index,
            } => {
                let b = self.study.practice[block].clone();
                let seed = seed::stream(
                    self.ids.seed,
                    &self.ids.participant,
                    Stream::Practice,
                    index as u64,
                );
                let first = trial == 1 || self.resumed_here();
                match self.start_run(b, seed, None, trial, 1, first) {
                    Ok(run) => Phase::Trial(Box::new(run)),
                    Err(e) => Phase::Stopped(format!("{e:#}")),
                }
            }
            Step::Trial(slot) => {
                let b = plan::block_of(&self.study, &slot).clone();
                let seed = seed::trial(self.ids.seed, &self.ids.participant, slot.trial_overall);
                let attempt = self.attempts.get(&slot.trial_overall).copied().unwrap_or(0) + 1;
                let first = slot.trial_in_block == 1 || self.resumed_here();
                match self.start_run(b, seed, Some(slot), slot.trial_in_block, attempt, first) {
                    Ok(run) => Phase::Trial(Box::new(run)),
                    Err(e) => Phase::Stopped(format!("{e:#}")),
                }
            }
            Step::Survey {
                survey, condition, ..
            } => {
                let mut spec = self.study.surveys[survey].clone();
                // The TLX pairs in an order of the participant's own (the same on a resume).
                let index = (1u64 << 40) | self.cursor as u64;
                let seed = seed::stream(self.ids.seed, &self.ids.participant, Stream::Order, index);
                crate::study::tlx::shuffle_pairs(&mut spec, &mut ChaCha8Rng::seed_from_u64(seed));
                if spec.random_order {
                    // Its own stream, so that the TLX pairs stay as they were drawn.
                    let index = (1u64 << 41) | self.cursor as u64;
                    let seed =
                        seed::stream(self.ids.seed, &self.ids.participant, Stream::Order, index);
                    spec.shuffle_items(&mut ChaCha8Rng::seed_from_u64(seed));
                }
                let condition = self.study.conditions[condition].name.clone();
                Phase::Survey(SurveyForm::new(spec, condition, now))
            }
            Step::Break { .. } => Phase::Break {
                until: now + self.study.session.break_between_conditions_s,
            },
            Step::End => Phase::End,
        };
        self.countdown_pending = false;
    }

    /// True for the first step entered after a resume (it gets a countdown).
    pub(super) fn resumed_here(&self) -> bool {
        self.countdown_pending
    }

    /// The tick rows of the block's completed trials, in trial order: what a freshly built
    /// robot that learns across trials is fed ([`trial::catch_up`]), so that its belief is the
    /// one an uninterrupted session would have.
    pub(super) fn earlier_ticks(&self, block: &str) -> anyhow::Result<Vec<Vec<TickRow>>> {
        let files = self.tick_files.get(block).map_or(&[][..], Vec::as_slice);
        let read = |f: &String| log::read_ticks(&self.log.dir.join(f));
        files.iter().map(read).collect()
    }

    pub(super) fn start_run(
        &mut self,
        block: Block,
        seed: u64,
        slot: Option<TrialSlot>,
        trial_in_block: usize,
        attempt: u32,
        first_of_block: bool,
    ) -> anyhow::Result<TrialRun> {
        let world = protocol::world_for(&block);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start = world.start(block.jitter.then_some(&mut rng));
        let history = self.histories.get(&block.name).cloned().unwrap_or_default();
        let planner_seed = seed::planner(self.ids.seed, &self.ids.participant, seed);
        let mut robot = self.factory.build(&block, planner_seed)?;
        if robot.carries_belief() {
            let earlier = self.earlier_ticks(&block.name)?;
            trial::catch_up(&mut robot, &history, &earlier);
        }
        let spec = TrialSpec {
            steps: block.steps,
            interaction: trial_in_block - 1,
            ends_early: true,
        };
        let countdown = (first_of_block || self.study.session.countdown_every_trial)
            && self.study.session.countdown_s > 0.0;
        let choice = block.choose.as_ref().map(|c| ChoiceRun {
            freeze_tick: c.freeze_tick(block.dt),
            start_speed: start.human.speed,
            asked_s: None,
            shown_s: None,
            before_pauses_s: 0.0,
            chosen: None,
        });
        Ok(TrialRun {
            choice,
            countdown_until: countdown.then_some(self.now + self.study.session.countdown_s),
            seed,
            attempt,
            practice: slot.is_none(),
            slot,
            trial_in_block,
            robot_present: robot.present(),
            paused: false,
            started_s: None,
            trial: Trial::start(world, start, spec, history, robot),
            block,
        })
    }
}
