//! Simulated humans: the role-switching Stackelberg driver, rule-based humans, static humans.
