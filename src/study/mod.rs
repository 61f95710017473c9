//! The study manager: protocols, counterbalancing, the session, crash-safe logs, resume.
