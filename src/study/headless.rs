//! A whole protocol with a simulated participant, writing exactly the files a real session
//! writes, through the same [`Session`] a windowed session uses. Run again with the same
//! participant and output folder after a kill, it resumes the unfinished session.

use super::participant::SimulatedParticipant;
use super::protocol::{FieldKind, SCREENING};
use super::robot::SyncFactory;
use super::session::{Input, NewSession, Response, Screen, Session};
use crate::humans::HumanDriver;
use crate::seed::{self, Stream};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Clone, Debug)]
pub struct HeadlessOptions {
    pub protocol: PathBuf,
    pub participant: String,
    pub human: String,
    pub out: PathBuf,
    pub seed: Option<u64>,
    pub planner: Option<String>,
    /// Start a second session of a participant who completed the study ([`NewSession::new_session`]).
    pub new_session: bool,
    /// Draw each participant from this population instead of `human` (participant number N is
    /// human N of a run seeded with the session's seed, as `simulate --population` draws them).
    pub population: Option<PathBuf>,
}

/// The machine-readable summary the CLI prints.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct HeadlessReport {
    pub session_dir: PathBuf,
    pub resumed: bool,
    pub trials_logged: usize,
    pub ticks_simulated: u64,
    /// The participant failed the screening (or practice short of its criterion ended the
    /// session); absent otherwise.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub screened_out: bool,
}

/// Runs (or resumes) the participant's session to its end.
pub fn run(opts: &HeadlessOptions) -> anyhow::Result<HeadlessReport> {
    let spec = match &opts.population {
        Some(p) => drawn_spec(opts, p)?,
        None => opts.human.clone(),
    };
    let human = SimulatedParticipant::load(&spec)?;
    let mut session = Session::open(
        &NewSession {
            out_root: opts.out.clone(),
            protocol_path: opts.protocol.clone(),
            participant: opts.participant.clone(),
            seed_override: opts.seed,
            planner_override: opts.planner.clone(),
            simulated_human: Some(human.name.clone()),
            new_session: opts.new_session,
        },
        Box::new(SyncFactory),
    )?;
    let resumed = session.was_resumed();
    let ticks = drive(&mut session, &human)?;
    Ok(HeadlessReport {
        session_dir: session.dir().to_path_buf(),
        resumed,
        trials_logged: super::log::read_trials(session.dir())?.len(),
        ticks_simulated: ticks,
        screened_out: matches!(session.screen(), Screen::ScreenedOut { .. }),
    })
}

/// The participant's name in the population `p`: human N for participant number N, drawn with
/// the session's seed (`--seed`, else the protocol's).
fn drawn_spec(opts: &HeadlessOptions, p: &std::path::Path) -> anyhow::Result<String> {
    let n = super::counterbalance::participant_number(&opts.participant).ok_or_else(|| {
        anyhow::anyhow!(
            "--population draws human N for participant number N, and {} has no number\n  fix: \
             use IDs that end in a number (P01, P02, ...)",
            opts.participant
        )
    })?;
    let seed = match opts.seed {
        Some(s) => s,
        None => super::protocol::load(&opts.protocol)?.seed,
    };
    // Check it now, so that a bad population is one error, not one per participant.
    crate::humans::population::Population::load(p)?;
    Ok(super::participant::drawn_name(p, seed, n as usize))
}

/// Advances the simulated clock, staying on a grid of 1/1024 s so that every difference of clock
/// readings (survey response times) is exact and does not depend on when the run started, which
/// makes a resumed run write the same bytes as an uninterrupted one.
fn advance(now: &mut f64, by: f64) {
    *now = ((*now + by) * 1024.0).ceil() / 1024.0;
}

/// Plays the participant's part until the session ends; returns the ticks simulated.
pub fn drive(session: &mut Session, human: &SimulatedParticipant) -> anyhow::Result<u64> {
    drive_while(session, human, &mut |_| true)
}

/// [`drive`], stopping before the next input as soon as `go_on` says no (the session is left as
/// a crash would leave it: what is logged stays, the trial in progress is lost).
pub fn drive_while(
    session: &mut Session,
    human: &SimulatedParticipant,
    go_on: &mut dyn FnMut(&Session) -> bool,
) -> anyhow::Result<u64> {
    let mut now = 0.0;
    // Inputs in a row that moved nothing: a session that never advances is a bug, reported
    // rather than spun on at full CPU.
    let mut idle = 0u32;
    let mut driver: Option<(String, u32, Box<dyn HumanDriver>)> = None;
    let mut ticks = 0u64;
    let (seed, participant) = (session.ids().seed, session.ids().participant.clone());
    loop {
        if !go_on(session) {
            return Ok(ticks);
        }
        let key = session.step_key();
        let rng_for = |key: &str| {
            let h = key
                .bytes()
                .fold(0u64, |h, b| h.wrapping_mul(131).wrapping_add(b as u64));
            ChaCha8Rng::seed_from_u64(seed::stream(seed, &participant, Stream::Survey, h))
        };
        let input = match session.screen() {
            Screen::End { .. }
            | Screen::Declined { .. }
            | Screen::ScreenedOut { .. }
            | Screen::Quit { .. } => {
                return Ok(ticks);
            }
            Screen::Stopped { message } => anyhow::bail!("{message}"),
            Screen::Text { .. } => Input::Continue,
            Screen::Break { remaining_s } => {
                advance(&mut now, remaining_s);
                Input::Continue
            }
            Screen::Countdown { remaining_s, .. } => {
                advance(&mut now, remaining_s);
                Input::Time
            }
            Screen::Demographics(form) => {
                let mut rng = rng_for(&key);
                let n = form.spec.items.len();
                for i in 0..n {
                    let v = human.demographic(session.study(), i, &mut rng);
                    // A seeded response time, as every survey answer has (whole 1/1024 s).
                    advance(&mut now, rng.random_range(1024..6144) as f64 / 1024.0);
                    session.handle(now, Input::DemographicsSet { field: i, value: v });
                }
                Input::DemographicsSubmit
            }
            Screen::Consent(_) => Input::ConsentAgree,
            Screen::Survey(form) if form.spec.name == SCREENING => {
                let mut rng = rng_for(&key);
                let spec = form.spec.clone();
                for (i, item) in spec.items.iter().enumerate() {
                    let value = human.screening_answer(item, &mut rng);
                    advance(&mut now, rng.random_range(1024..6144) as f64 / 1024.0);
                    session.handle(now, Input::SurveySet { item: i, value });
                }
                Input::SurveySubmit
            }
            Screen::Survey(form) => {
                let mut rng = rng_for(&key);
                let spec = form.spec.clone();
                for (i, item) in spec.items.iter().enumerate() {
                    // Likert items draw as they did before the other types, so that a protocol
                    // of Likert items answers exactly as it did.
                    let input = match item.kind {
                        FieldKind::Likert { .. } => {
                            let (v, rt) = human.likert(&mut rng, spec.scale_of(item));
                            advance(&mut now, rt);
                            Input::SurveySelect { item: i, value: v }
                        }
                        _ => {
                            let value = human.answer(item, spec.scale, &mut rng);
                            advance(&mut now, rng.random_range(1024..6144) as f64 / 1024.0);
                            Input::SurveySet { item: i, value }
                        }
                    };
                    session.handle(now, input);
                }
                Input::SurveySubmit
            }
            Screen::Choice { choose, .. } => {
                let run = session.trial().expect("a choice screen has a trial");
                let d = &mut driver
                    .as_mut()
                    .expect("the trial's driver drove to the freeze")
                    .2;
                let first = d.goes_first(&run.world, run.state());
                let option = super::choice::pick(&choose.options, first);
                // A seeded response time, as every answer has (whole 1/1024 s).
                let mut rng = rng_for(&format!("{key} attempt {} choice", run.attempt));
                advance(&mut now, rng.random_range(1024..4096) as f64 / 1024.0);
                Input::Choose { option }
            }
            Screen::Trial(_) => {
                let run = session.trial().expect("a trial screen has a trial");
                let fresh = !matches!(&driver, Some((k, a, _)) if *k == key && *a == run.attempt);
                if fresh {
                    let hseed = seed::stream(seed, &participant, Stream::Human, run.seed);
                    let mut d = human.driver(hseed, &run.history);
                    d.begin_interaction(&run.world, &run.history);
                    let (z, phi) = d.truth();
                    let truth = format!("{key} attempt {}: z {z}; phi {phi}", run.attempt);
                    driver = Some((key.clone(), run.attempt, d));
                    session.note("simulated_human", &truth)?;
                }
                let d = &mut driver.as_mut().expect("driver built above").2;
                // A watch-and-choose trial's car follows its script (the session ignores this).
                let u = match run.choice {
                    Some(_) => crate::world::Control::ZERO,
                    None => d.act(&run.world, run.state(), run.last_robot()),
                };
                ticks += 1;
                advance(&mut now, run.block.dt);
                Input::Tick { human: u }
            }
        };
        if session.handle(now, input) == Response::Accepted {
            idle = 0;
        } else {
            idle += 1;
            if idle > 10_000 {
                anyhow::bail!(
                    "the session does not advance on step {key} (10 000 inputs refused in a \
                     row); this is a bug in influence-sim: please report it with the protocol"
                );
            }
        }
    }
}
