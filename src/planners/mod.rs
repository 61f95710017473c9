//! The driving planners (Stackelberg, Noise, One-Step, Latent, Unified) and the planner thread.
