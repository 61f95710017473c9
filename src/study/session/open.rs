//! Creating, locking and resuming a session: a new session's manifest and first step, a
//! resumed one's progress read back from its files, and the rules on who may start one (a
//! completed participant only on purpose; an unfinished session only under the protocol it
//! began with).

use super::*;

impl Session {
    /// Starts a new session: validates the protocol, picks the order, writes the manifest.
    ///
    /// Holds the participant's lock ([`ParticipantLock`]) from before the order is chosen until
    /// the session is dropped: a second process starting or resuming a session of the same
    /// participant and study is refused, naming the process that holds it.
    pub fn create(cfg: &NewSession, factory: Box<dyn RobotFactory>) -> anyhow::Result<Session> {
        validate_participant_id(&cfg.participant).map_err(anyhow::Error::msg)?;
        let study = protocol::load(&cfg.protocol_path)?;
        let lock = lock_participant(cfg, &study)?;
        Self::create_locked(cfg, factory, lock)
    }

    /// [`Session::create`] under a lock the caller already holds (taken before it looked for an
    /// unfinished session, so that nothing can start one in between).
    pub fn create_locked(
        cfg: &NewSession,
        factory: Box<dyn RobotFactory>,
        lock: ParticipantLock,
    ) -> anyhow::Result<Session> {
        validate_participant_id(&cfg.participant).map_err(anyhow::Error::msg)?;
        let text = protocol::read_text(&cfg.protocol_path).map_err(|(e, fix)| {
            let fix = if fix.is_empty() {
                "check the path".into()
            } else {
                fix
            };
            anyhow::anyhow!(
                "cannot read protocol {}: {e}\n  fix: {fix}",
                cfg.protocol_path.display()
            )
        })?;
        let mut study = protocol::parse(&text, &cfg.protocol_path)?;
        // One spelling in the manifest (one-step and one_step are the same planner).
        let planner_override = cfg
            .planner_override
            .as_deref()
            .map(crate::planners::canonical_name);
        if let Some(p) = &planner_override {
            study.override_planner(p)?;
        }
        crate::study::resume::refuse_damaged(&cfg.out_root, &study.name, &cfg.participant)?;
        let repeat_of = refuse_completed(cfg, &study.name)?;
        let seed = cfg.seed_override.unwrap_or(study.seed);
        let n_rows = counterbalance::cycle(&study);
        let completed = crate::study::resume::completed_rows(&cfg.out_root, &study.name);
        let row = counterbalance::row_for(
            study.counterbalance.assign,
            &cfg.participant,
            n_rows,
            &completed,
        )
        .map_err(anyhow::Error::msg)?;
        let order = Order::for_participant(&study, &cfg.participant, seed, row);
        let (condition_order, block_order) = order.names(&study);
        let base = cfg.out_root.join(&study.name).join(&cfg.participant);
        let (session, dir) = fresh_session_dir(&base);
        let manifest = Manifest {
            format: 1,
            program: env!("CARGO_PKG_NAME").into(),
            program_version: env!("CARGO_PKG_VERSION").into(),
            study: study.name.clone(),
            protocol_path: cfg.protocol_path.display().to_string(),
            protocol_sha256: protocol::hash(&text),
            protocol_text: text,
            participant: cfg.participant.clone(),
            participant_number: counterbalance::participant_number(&cfg.participant),
            session: session.clone(),
            created_at: log::utc_now(),
            seed,
            latin_square_row: order.latin_square_row,
            square_rows: Order::square_rows(&study, row),
            condition_order,
            block_order,
            planner_override,
            simulated_human: cfg.simulated_human.clone(),
            resolved: study.clone(),
        };
        let log = SessionLog::create(&dir, &manifest)?;
        log.event(
            0.0,
            "session_start",
            &format!("participant {} seed {seed}", cfg.participant),
        )?;
        if let Some(done) = repeat_of {
            let how = match crate::study::resume::is_screened_out(&done) {
                true => "screened-out",
                false => "completed",
            };
            let detail = format!(
                "a second session was asked for; the {how} one is {}",
                done.display()
            );
            log.event(0.0, "repeat_participant", &detail)?;
        }
        let ids = SessionIds {
            participant: cfg.participant.clone(),
            session,
            seed,
        };
        let steps = plan::steps(&study, &order);
        let mut s = Session {
            study,
            ids,
            steps,
            cursor: 0,
            phase: Phase::End,
            log,
            factory,
            histories: BTreeMap::new(),
            tick_files: BTreeMap::new(),
            attempts: BTreeMap::new(),
            practice: Vec::new(),
            now: 0.0,
            clock_offset: 0.0,
            resumed: false,
            countdown_pending: false,
            _lock: lock,
        };
        s.enter_step();
        Ok(s)
    }

    /// Resumes the participant's unfinished session of the protocol's study, or starts one if
    /// there is none: what `headless` does, and `run --protocol F --participant ID`. The lock is
    /// taken before looking, so two processes can never both start (or both resume) a session of
    /// one participant. An unfinished session started with another `--seed` or `--planner` is
    /// refused rather than left behind.
    pub fn open(cfg: &NewSession, factory: Box<dyn RobotFactory>) -> anyhow::Result<Session> {
        validate_participant_id(&cfg.participant).map_err(anyhow::Error::msg)?;
        let study = protocol::load(&cfg.protocol_path)?;
        let lock = lock_participant(cfg, &study)?;
        crate::study::resume::refuse_damaged(&cfg.out_root, &study.name, &cfg.participant)?;
        match crate::study::resume::find_unfinished(&cfg.out_root, &study.name, &cfg.participant) {
            Some(dir) if !cfg.new_session => {
                let m = log::read_manifest(&dir)?;
                refuse_changed_protocol(&dir, &m, &cfg.protocol_path)?;
                let canonical =
                    |p: &Option<String>| p.as_deref().map(crate::planners::canonical_name);
                if cfg.seed_override.is_some_and(|s| s != m.seed)
                    || canonical(&cfg.planner_override) != canonical(&m.planner_override)
                {
                    anyhow::bail!(
                        "{} is an unfinished session of {} with seed {} and planner override \
                         {:?}\n  fix: resume it with the same --seed/--planner, or move it away \
                         to start anew",
                        dir.display(),
                        cfg.participant,
                        m.seed,
                        m.planner_override
                    );
                }
                Self::resume_locked(&dir, factory, lock)
            }
            _ => Self::create_locked(cfg, factory, lock),
        }
    }

    /// Continues an unfinished session from its folder: same protocol (from the manifest), same
    /// order, same seeds, at the step after the last one finished.
    ///
    /// Holds the participant's lock, as [`Session::create`] does.
    pub fn resume(dir: &Path, factory: Box<dyn RobotFactory>) -> anyhow::Result<Session> {
        let lock = ParticipantLock::for_session_dir(dir)?;
        if let Ok(m) = log::read_manifest(dir) {
            refuse_changed_protocol(dir, &m, Path::new(&m.protocol_path))?;
        }
        Self::resume_locked(dir, factory, lock)
    }

    /// [`Session::resume`] under a lock the caller already holds.
    pub fn resume_locked(
        dir: &Path,
        factory: Box<dyn RobotFactory>,
        lock: ParticipantLock,
    ) -> anyhow::Result<Session> {
        let manifest = log::read_manifest(dir)?;
        if crate::study::resume::is_declined(dir) {
            anyhow::bail!(
                "{}: the participant declined consent in this session, so there is nothing to \
                 resume\n  fix: start a new session if they have changed their mind",
                dir.display()
            );
        }
        if crate::study::resume::is_screened_out(dir) {
            anyhow::bail!(
                "{}: the participant was screened out in this session (events.log, \
                 screened_out), so there is nothing to resume\n  fix: pass --new-session to \
                 start them again on purpose",
                dir.display()
            );
        }
        validate_participant_id(&manifest.participant).map_err(|e| {
            anyhow::anyhow!(
                "{} names participant {:?}: {e}\n  fix: the manifest was edited; restore it or \
                 rebuild it with `influence-sim repair {}`",
                dir.join(log::MANIFEST).display(),
                manifest.participant,
                dir.display()
            )
        })?;
        let study = manifest.resolved.clone();
        let order = Order::from_names(
            &study,
            &manifest.condition_order,
            &manifest.block_order,
            manifest.latin_square_row,
        )?;
        log::check_headers(dir)?;
        let log = SessionLog::reopen(dir)?;
        let dropped =
            crate::study::resume::drop_incomplete_last_form(dir, &study).map_err(|e| {
                anyhow::anyhow!(
                    "cannot repair {}: {e}\n  fix: check the permissions of the session folder",
                    dir.join(log::SURVEYS).display()
                )
            })?;
        let steps = plan::steps(&study, &order);
        let progress = crate::study::resume::Progress::read(dir, &manifest, &steps)?;
        crate::study::chain::refuse_changed(dir)?;
        let ids = SessionIds {
            participant: manifest.participant.clone(),
            session: manifest.session.clone(),
            seed: manifest.seed,
        };
        // On the headless clock's 1/1024 s grid, so that clock differences (survey response
        // times) stay exact and a resumed run writes what an uninterrupted one does.
        let clock = (progress.clock_s * 1024.0).ceil() / 1024.0;
        log.event(clock, "resume", &format!("at step {}", progress.cursor))?;
        if dropped > 0 {
            log.event(
                clock,
                "survey_incomplete",
                &format!("{dropped} answers of a form cut off by a crash removed; asked again"),
            )?;
        }
        let mut s = Session {
            study,
            ids,
            steps,
            cursor: progress.cursor,
            phase: Phase::End,
            log,
            factory,
            histories: progress.histories,
            tick_files: progress.tick_files,
            attempts: progress.attempts,
            practice: log::read_practice(dir)?,
            now: clock,
            clock_offset: clock,
            resumed: true,
            countdown_pending: true,
            _lock: lock,
        };
        if let Some((trial, attempt)) = progress.interrupted {
            s.log_interrupted(trial, attempt)?;
        }
        if !s.settle()? {
            s.enter_step();
        }
        Ok(s)
    }

    /// Logs the attempt a crash cut off (status interrupted; its ticks were lost), so that the
    /// record shows the participant drove part of it and the next attempt is numbered after it.
    pub(super) fn log_interrupted(&mut self, trial: usize, attempt: u32) -> anyhow::Result<()> {
        let Some(Step::Trial(slot)) = self.steps.get(self.cursor).cloned() else {
            return Ok(());
        };
        debug_assert_eq!(slot.trial_overall, trial);
        let block = plan::block_of(&self.study, &slot).clone();
        let seed = seed::trial(self.ids.seed, &self.ids.participant, trial);
        let row = self.slot_row(&block, &slot, seed, attempt, Status::Interrupted);
        self.log.append_trial(&row)?;
        self.log.event(
            self.now,
            "interrupted",
            &crate::study::resume::trial_start_detail(trial, attempt),
        )?;
        self.attempts.insert(trial, attempt);
        Ok(())
    }
}

/// The participant's completed session of this study, when `cfg` asks for a second one; an
/// error naming it and the flag when it does not (one rule for the launcher, `run` and
/// `headless`: a completed participant is never run again by accident).
fn refuse_completed(cfg: &NewSession, study: &str) -> anyhow::Result<Option<PathBuf>> {
    let Some(done) = crate::study::resume::find_completed(&cfg.out_root, study, &cfg.participant)
    else {
        return Ok(None);
    };
    if !cfg.new_session && crate::study::resume::is_screened_out(&done) {
        anyhow::bail!(
            "participant {} was screened out of study {} (session {})\n  fix: use another \
             participant ID, or pass --new-session to start them again on purpose (logged as \
             repeat_participant; the launcher's \"Start a second session\" does the same)",
            cfg.participant,
            study,
            done.display()
        );
    }
    if !cfg.new_session {
        anyhow::bail!(
            "participant {} has already completed study {} (session {})\n  fix: use another \
             participant ID, or pass --new-session to start a second session on purpose (logged \
             as repeat_participant; the launcher's \"Start a second session\" does the same)",
            cfg.participant,
            study,
            done.display()
        );
    }
    Ok(Some(done))
}

/// Refuses to resume `dir` when the protocol file `path` no longer is the one the session began
/// with: the session would go on under the old protocol (the manifest's) while the researcher
/// believes the edit applies.
fn refuse_changed_protocol(dir: &Path, m: &Manifest, path: &Path) -> anyhow::Result<()> {
    let Ok(text) = protocol::read_text(path) else {
        return Ok(());
    };
    let now = protocol::hash(&text);
    if now != m.protocol_sha256 {
        anyhow::bail!(
            "{} is an unfinished session that began under another version of {} (sha256 {} \
             then, {} now)\n  fix: restore the protocol as it was (its text is in the session's \
             manifest.json, protocol_text) to resume, or pass --new-session to start a new \
             session under the edited protocol (the unfinished one is left as it is)",
            dir.display(),
            path.display(),
            m.protocol_sha256,
            now
        );
    }
    Ok(())
}

fn fresh_session_dir(base: &Path) -> (String, PathBuf) {
    let name = log::session_name_now();
    let mut candidate = name.clone();
    let mut k = 1;
    while base.join(&candidate).exists() {
        k += 1;
        candidate = format!("{name}-{k}");
    }
    (candidate.clone(), base.join(candidate))
}

/// Creates the study's and the participant's folders (and the lock folder) with the protocol's
/// access ([`crate::study::access`]) and locks the participant.
fn lock_participant(cfg: &NewSession, study: &Study) -> anyhow::Result<ParticipantLock> {
    let dir = cfg.out_root.join(&study.name).join(&cfg.participant);
    let access = study.session.permissions;
    for d in [
        dir.clone(),
        crate::study::lock::lock_path(&dir).with_file_name(""),
    ] {
        access.create_dir_all(&d).map_err(|e| {
            anyhow::anyhow!(
                "cannot create {}: {e}\n  fix: check that the data folder is writable",
                d.display()
            )
        })?;
    }
    ParticipantLock::acquire(&dir)
}
