//! Generative models for POMDPs and MOMDPs (observed part kept apart from the latent part).
