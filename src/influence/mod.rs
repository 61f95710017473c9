//! The paper's framework: the human model (z, phi, g_s, g_l) and the interaction history. The
//! generic MOMDP trait and particle belief it is planned with are the solver's
//! (`solver::pomdp`, `solver::belief`): they use nothing of the driving code.

pub mod history;
pub mod human;
