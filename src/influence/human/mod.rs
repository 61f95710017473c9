//! The human model family of eqs. I2-I4: pi_H(s, z), g_s, g_l, and the likelihood of a human
//! action.
//!
//! - **pi_H(s, z)** (eq. I2): a noisily rational driver. It scores a small set of candidate
//!   manoeuvres ([`Intent`]s: a lane offset and an acceleration held for a short horizon) by the
//!   human's reward r_H (eq. U2, [`crate::world::RewardWeights`]) summed over the look-ahead, and
//!   picks one with Boltzmann probability `exp(beta * R_H)`. What it expects of the robot depends
//!   on its short-term strategy z:
//!   - [`Z::Follower`] plays second: it takes the robot's behaviour as given (the robot's known
//!     plan, or what it sees the robot doing) and best-responds, e.g. yields when the robot merges.
//!   - [`Z::Leader`] plays first: it expects the robot to respond to it (to brake when it would
//!     otherwise hit the human), so it keeps accelerating to pass or block.
//! - **g_s** (eq. I3) and **g_l** (eq. I4): z is the role the human plays in one interaction; phi
//!   is its adaptation rule ([`Rule`]) together with the role that rule currently prescribes
//!   ([`Phi::mode`]). g_l moves the mode on by one interaction, from the mode before it and the
//!   recent history (e.g. "plays first once the robot got in front in more than k of the last m
//!   interactions; reverts to playing second after a crash"); [`Phi::after`] folds it over a
//!   whole history. g_s draws the next interaction's z from the mode. Both are plain functions
//!   so that planners and simulated humans share them.
//! - **likelihood**: the density of an observed human control under each z: the Boltzmann mixture
//!   of the candidates' first controls, each widened by a Gaussian kernel, plus a small uniform
//!   "outlier" part so that one odd action never rules a hypothesis out.
//!
//! The model is split by job: [`adaptation`] (z, phi, g_s, g_l), [`manoeuvre`] (the candidate
//! manoeuvres and the geometry they use), [`rollout`] (the look-ahead and its reward) and
//! [`boltzmann`] (pi_H and the likelihood). Everything is re-exported here.

pub mod adaptation;
pub mod boltzmann;
pub mod manoeuvre;
pub mod rollout;

pub use adaptation::*;
pub use boltzmann::*;
pub use manoeuvre::*;
pub use rollout::*;
