//! influence-sim: a driving simulator for studies of robots that influence humans over long-term
//! interaction (Sagheb, Parekh, Pandya, Mun, Driggs-Campbell, Bajcsy and Losey, "A Unified
//! Framework for Robots that Influence Humans over Long-Term Interaction").
//!
//! The core (`world`, `influence`, `solver`, `planners`, `humans`, `toys`, `study`, `analysis`)
//! never imports the windowed parts (`render`, `ui`, `input`, `app`), so that headless runs,
//! replays and tests exercise the same code a participant meets.

pub mod analysis;
pub mod assets;
pub mod cli;
pub mod humans;
pub mod influence;
pub mod planners;
pub mod replay;
pub mod seed;
pub mod sim;
pub mod solver;
pub mod study;
pub mod sweep;
pub mod text;
pub mod toys;
pub mod trial;
pub mod world;

#[cfg(feature = "gui")]
pub mod app;
#[cfg(feature = "gui")]
pub mod input;
#[cfg(feature = "gui")]
pub mod render;
#[cfg(feature = "gui")]
pub mod ui;
