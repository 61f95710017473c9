//! The names of the files in a session folder (docs/data.md describes each), in one place below
//! the writers (`log`, `chain`) and the readers (`check`, `resume`, `repair`, `replay`).

pub const MANIFEST: &str = "manifest.json";
pub const TRIALS: &str = "trials.csv";
pub const SURVEYS: &str = "surveys.csv";
pub const EVENTS: &str = "events.log";
/// The folder of per-trial tick files (`ticks/trial_001.csv`, ...).
pub const TICKS: &str = "ticks";
pub const BELIEFS: &str = "beliefs.csv";
/// One row per practice drive (written from a session's first practice drive on).
pub const PRACTICE: &str = "practice.csv";
/// The hash chain over every write (study::chain).
pub const CHAIN: &str = "chain.csv";
