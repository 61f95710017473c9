//! The study manager: protocols, counterbalancing, the session state machine, crash-safe logs,
//! resume, and headless sessions with simulated participants.
//!
//! Free of windows: the GUI renders [`session::Session::screen`] and feeds it
//! [`session::Input`]s; the headless runner does the same with a simulated participant.

pub mod access;
pub mod chain;
pub mod check;
pub mod choice;
pub mod counterbalance;
pub mod estimate;
pub mod files;
pub mod headless;
pub mod launcher;
pub mod lock;
pub mod log;
pub mod participant;
pub mod pilot;
pub mod plan;
pub mod preview;
pub mod protocol;
pub mod repair;
pub mod resume;
pub mod robot;
pub mod session;
pub mod survey;
pub mod tlx;
