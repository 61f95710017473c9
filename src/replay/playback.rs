//! Playback of a loaded trial: where the cursor is, whether it runs, how fast, and what the
//! operator's keys and the scrub slider do to it. No window here, so it is tested directly; the
//! window (`app::watch`) only feeds it elapsed time and [`Command`]s and draws what it says.

use super::recording::{Recording, TickFrame};
use crate::planners::Hypothesis;

/// What the operator can ask for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// Space: pause, or resume (from the start again when at the end).
    TogglePause,
    /// Right / Left: pause and move this many ticks.
    Step(i64),
    /// The slider: go to this tick, keeping paused or running.
    Seek(usize),
    /// Home / End.
    Home,
    End,
    /// Up / Down: double or halve the speed.
    Faster,
    Slower,
}

/// Playback speeds allowed (times real time).
pub const MIN_SPEED: f64 = 1.0 / 16.0;
pub const MAX_SPEED: f64 = 16.0;
/// Longest frame gap played through at once (s): after a stall the playback does not jump.
pub const MAX_FRAME_GAP: f64 = 0.25;

pub struct Playback {
    pub recording: Recording,
    /// Position in ticks, fractional between two ticks while running.
    pos: f64,
    paused: bool,
    speed: f64,
}

impl Playback {
    /// Starts running from tick 0 at real speed.
    pub fn new(recording: Recording) -> Self {
        Playback {
            recording,
            pos: 0.0,
            paused: false,
            speed: 1.0,
        }
    }

    /// Starts paused at `tick` (clamped to the trial).
    pub fn paused_at(recording: Recording, tick: usize) -> Self {
        let mut p = Playback::new(recording);
        p.paused = true;
        p.seek(tick);
        p
    }

    pub fn with_speed(mut self, speed: f64) -> Self {
        self.speed = clamp_speed(speed);
        self
    }

    pub fn last_tick(&self) -> usize {
        self.recording.last_tick()
    }

    /// The tick shown: the last one reached.
    pub fn tick(&self) -> usize {
        (self.pos.floor() as usize).min(self.last_tick())
    }

    /// How far between [`Playback::tick`] and the next one (0 when paused on a tick).
    pub fn alpha(&self) -> f64 {
        (self.pos - self.tick() as f64).clamp(0.0, 1.0)
    }

    pub fn is_paused(&self) -> bool {
        self.paused
    }

    pub fn at_end(&self) -> bool {
        self.tick() == self.last_tick()
    }

    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The frame at the cursor, and the next one (the same at the end) for interpolation.
    pub fn frames(&self) -> (&TickFrame, &TickFrame) {
        let f = &self.recording.frames;
        let k = self.tick();
        (&f[k], &f[(k + 1).min(f.len() - 1)])
    }

    /// The robot's belief after the tick shown, when its planner keeps one.
    pub fn belief(&self) -> Option<&[Hypothesis]> {
        self.recording
            .belief
            .as_ref()
            .map(|b| b.frames[self.tick().min(b.frames.len() - 1)].as_slice())
    }

    /// Plays `elapsed` real seconds; reaching the end pauses there.
    pub fn advance(&mut self, elapsed: f64) {
        if self.paused {
            return;
        }
        let elapsed = if elapsed.is_finite() {
            elapsed.clamp(0.0, MAX_FRAME_GAP)
        } else {
            0.0
        };
        self.pos += elapsed * self.speed / self.recording.world.dt;
        let last = self.last_tick() as f64;
        if self.pos >= last {
            self.pos = last;
            self.paused = true;
        }
    }

    pub fn apply(&mut self, c: Command) {
        match c {
            Command::TogglePause => {
                if self.paused && self.at_end() {
                    self.pos = 0.0;
                }
                self.paused = !self.paused;
                if self.paused {
                    // Stop on a whole tick, so what is shown is a logged state.
                    self.pos = self.tick() as f64;
                }
            }
            Command::Step(d) => {
                self.paused = true;
                let to = (self.tick() as i64 + d).clamp(0, self.last_tick() as i64);
                self.pos = to as f64;
            }
            Command::Seek(t) => self.seek(t),
            Command::Home => self.seek(0),
            Command::End => self.seek(self.last_tick()),
            Command::Faster => self.speed = clamp_speed(self.speed * 2.0),
            Command::Slower => self.speed = clamp_speed(self.speed / 2.0),
        }
    }

    fn seek(&mut self, tick: usize) {
        self.pos = tick.min(self.last_tick()) as f64;
    }
}

fn clamp_speed(s: f64) -> f64 {
    if s.is_finite() {
        s.clamp(MIN_SPEED, MAX_SPEED)
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::super::belief::BeliefTrack;
    use super::super::recording::frames;
    use super::*;
    use crate::study::log::{TickRow, TrialRow};
    use crate::world::{Control, SceneKind, World};

    /// A real 40-tick highway trial (dt 0.05 s), the human accelerating, with a made-up belief
    /// whose p(leader) is tick / 40.
    fn recording() -> Recording {
        let world = World::from_kind(SceneKind::Highway, 0.05);
        let mut s = world.start::<rand_chacha::ChaCha8Rng>(None);
        let mut ticks = vec![TickRow::start(&world, &s)];
        for _ in 0..40 {
            let (h, r) = (Control::new(0.0, 1.0), Control::ZERO);
            let (next, t) = world.step(&s, h, r).unwrap();
            ticks.push(TickRow::new(&next, h, r, &t, false, 0.05));
            s = next;
        }
        let belief = BeliefTrack {
            from_observations: true,
            planner: "test".into(),
            carried: false,
            earlier_trials: 0,
            frames: (0..=40)
                .map(|k| {
                    vec![Hypothesis {
                        name: "phi=fixed:leader".into(),
                        probability: k as f64 / 40.0,
                    }]
                })
                .collect(),
        };
        Recording {
            session_dir: "s".into(),
            participant: "P1".into(),
            row: TrialRow {
                participant: "P1".into(),
                trial_in_block: 1,
                trial_overall: 1,
                ticks: 40,
                attempt: 1,
                steps: 40,
                tick_file: "ticks/trial_001.csv".into(),
                ..TrialRow::default()
            },
            world,
            robot_present: true,
            frames: frames(&ticks),
            belief: Some(belief),
        }
    }

    #[test]
    fn plays_at_real_speed_and_stops_at_the_end() {
        let mut p = Playback::new(recording());
        assert_eq!((p.tick(), p.is_paused()), (0, false));
        // 0.5 s at dt 0.05 s is 10 ticks, in frames of 1/60 s.
        for _ in 0..30 {
            p.advance(1.0 / 60.0);
        }
        assert_eq!(p.tick(), 10);
        assert!(p.frames().0.t > 0.49 && p.frames().0.t < 0.51);
        for _ in 0..200 {
            p.advance(1.0 / 60.0);
        }
        assert_eq!(p.tick(), 40);
        assert!(p.is_paused() && p.at_end());
        assert_eq!(p.alpha(), 0.0);
        // Space at the end plays again from the start.
        p.apply(Command::TogglePause);
        assert_eq!((p.tick(), p.is_paused()), (0, false));
    }

    #[test]
    fn a_stall_does_not_jump() {
        let mut p = Playback::new(recording());
        p.advance(10.0);
        assert_eq!(p.tick(), 5, "at most MAX_FRAME_GAP per frame");
        p.advance(f64::NAN);
        assert_eq!(p.tick(), 5);
    }

    #[test]
    fn pause_step_seek_home_end() {
        let mut p = Playback::new(recording());
        p.advance(0.2 + 0.01); // 4.2 ticks
        assert_eq!(p.tick(), 4);
        assert!(p.alpha() > 0.1);
        p.apply(Command::TogglePause);
        assert!(p.is_paused());
        assert_eq!((p.tick(), p.alpha()), (4, 0.0));
        p.advance(1.0);
        assert_eq!(p.tick(), 4, "paused does not move");
        p.apply(Command::Step(1));
        assert_eq!(p.tick(), 5);
        p.apply(Command::Step(-1));
        p.apply(Command::Step(-1));
        assert_eq!(p.tick(), 3);
        p.apply(Command::Step(-10));
        assert_eq!(p.tick(), 0, "clamped at the start");
        p.apply(Command::End);
        assert_eq!(p.tick(), 40);
        p.apply(Command::Step(1));
        assert_eq!(p.tick(), 40, "clamped at the end");
        p.apply(Command::Home);
        assert_eq!(p.tick(), 0);
        p.apply(Command::Seek(17));
        assert_eq!(p.tick(), 17);
        p.apply(Command::Seek(1000));
        assert_eq!(p.tick(), 40);
        // Stepping while running pauses.
        let mut p = Playback::new(recording());
        p.apply(Command::Step(1));
        assert!(p.is_paused());
        assert_eq!(p.tick(), 1);
    }

    #[test]
    fn speed_doubles_and_halves_within_limits() {
        let mut p = Playback::new(recording());
        p.apply(Command::Faster);
        assert_eq!(p.speed(), 2.0);
        p.advance(0.1); // 0.2 s of trial = 4 ticks
        assert_eq!(p.tick(), 4);
        for _ in 0..10 {
            p.apply(Command::Faster);
        }
        assert_eq!(p.speed(), MAX_SPEED);
        for _ in 0..20 {
            p.apply(Command::Slower);
        }
        assert_eq!(p.speed(), MIN_SPEED);
        assert_eq!(Playback::new(recording()).with_speed(f64::NAN).speed(), 1.0);
    }

    #[test]
    fn belief_and_measures_follow_the_cursor() {
        let mut p = Playback::paused_at(recording(), 10);
        assert!(p.is_paused());
        let b = p.belief().unwrap();
        assert_eq!(b[0].probability, 0.25);
        p.apply(Command::End);
        assert_eq!(p.belief().unwrap()[0].probability, 1.0);
        let (f, next) = p.frames();
        assert_eq!(f, next, "the last frame has no successor");
        assert!(f.lane_progress > 0.0, "the accelerating human progressed");
        p.apply(Command::Home);
        assert_eq!(p.frames().0.lane_progress, 0.0);
        assert_eq!(Playback::paused_at(recording(), 99).tick(), 40);
    }
}
