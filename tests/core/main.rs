//! Every test that needs no window, in one binary: one link instead of one per file, and the
//! library's generics compiled once. Each module is one area's tests (`cargo test --test core
//! solver_tiger` runs one). Tests run in parallel across modules, so none may change the
//! process's environment or working directory.

mod replay_common;

mod analysis_bad_rows;
mod analysis_pipeline;
mod analysis_power;
mod analysis_report;
mod analysis_sources;
mod analysis_stats;
mod analyze_end_to_end;
mod cli_help;
mod humans_population;
mod humans_rules;
mod humans_spec;
mod module_graph;
mod planners_baselines;
mod planners_human_model;

mod replay_golden;
mod replay_mismatch;
mod sim2_planners;
mod simulate_output;
mod solver_belief;
mod solver_lightdark;
mod solver_search;
mod solver_tiger;
mod study_beliefs;
mod study_chain;
mod study_check;
mod study_choice;
mod study_counterbalance;
mod study_damage;
mod study_errors;
mod study_fuzz;
mod study_headless;
mod study_interrupted;
mod study_item_order;
mod study_kill;
mod study_lock;
mod study_permissions;
mod study_protocols;
mod study_questions;
mod study_screening;
mod study_session;
mod study_threaded;
mod study_trial_end;
mod sweep;
mod sweep_slurm;
mod toys_dynamics;
mod toys_family;
mod toys_fo_value;
mod toys_optimum;
mod trial_driver;
mod trial_runner;
mod unified_behaviour;
mod unified_family;
mod unified_later_interactions;
mod unified_search_mode;
mod world_dynamics;
mod world_geometry;
mod world_measures;
mod world_roundabout_lanes;
mod world_scenes;
