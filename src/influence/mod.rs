//! The paper's framework: the human model (z, phi, g_s, g_l), the generative MOMDP trait and the
//! particle belief.

pub mod belief;
pub mod history;
pub mod human;
pub mod pomdp;
