//! Seeds derived from seeds, for every run that must be reproducible from one number: SplitMix64
//! (Steele, Lea and Flood 2014; the finaliser of Vigna's `splitmix64.c`), so that nearby inputs
//! (participant 7 and 8, trial 3 and 4) get unrelated streams, and part k's seed does not depend
//! on what else runs.
//!
//! This module is the only place a seed is derived. Simulations ([`derive`]) index a run seed by
//! human, method and environment; a study session ([`stream`], [`trial`], [`planner`]) by
//! participant, stream and index, so that a resumed session gets exactly the seeds the
//! uninterrupted one would have: seeds are hashed, never drawn from a running RNG.

/// The golden-ratio increment of SplitMix64.
pub const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's finaliser: spreads nearby inputs over the whole range.
pub fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of one part of a run, from the run's seed and the part's indices: SplitMix64's
/// stream advanced by each index in turn (simulation k's human 7 is the same person whatever
/// else runs).
pub fn derive(seed: u64, parts: &[u64]) -> u64 {
    parts.iter().fold(seed ^ GAMMA, |x, &p| {
        mix(x.wrapping_add(p).wrapping_add(GAMMA))
    })
}

/// What a study session's derived seed is for; different streams of the same index never share a
/// seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// Start-pose jitter and the trial's own randomness.
    Trial = 1,
    Planner = 2,
    Human = 3,
    Survey = 4,
    Order = 5,
    Practice = 6,
}

/// FNV-1a: a stable hash of the participant ID (std's hasher may change between releases).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The seed of item `index` of `stream` for this participant of a study.
pub fn stream(study_seed: u64, participant: &str, stream: Stream, index: u64) -> u64 {
    let mut h = mix(study_seed ^ GAMMA);
    h = mix(h ^ fnv1a(participant.as_bytes()));
    h = mix(h ^ (stream as u64).wrapping_mul(0xd6e8_feb8_6659_fd93));
    mix(h ^ index)
}

/// The seed of recorded trial `trial_overall` (1-based): start-pose jitter, and the root of the
/// planner's and the simulated human's seeds. A redo gets the same seed.
pub fn trial(study_seed: u64, participant: &str, trial_overall: usize) -> u64 {
    stream(study_seed, participant, Stream::Trial, trial_overall as u64)
}

/// The seed of the planner of the trial with seed `trial_seed` (replay rebuilds it from this).
pub fn planner(study_seed: u64, participant: &str, trial_seed: u64) -> u64 {
    stream(study_seed, participant, Stream::Planner, trial_seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mix_is_splitmix64s_finaliser() {
        // splitmix64.c from state 0: the first output is mix(0 + GAMMA).
        assert_eq!(mix(GAMMA), 0xe220_a839_7b1d_cdaf);
        assert_eq!(derive(0, &[]), GAMMA);
        assert_ne!(derive(1, &[7]), derive(1, &[8]));
    }

    #[test]
    fn study_seeds_differ_by_stream_index_and_participant() {
        let a = stream(1, "P01", Stream::Trial, 3);
        assert_ne!(a, stream(1, "P01", Stream::Trial, 4));
        assert_ne!(a, stream(1, "P02", Stream::Trial, 3));
        assert_ne!(a, stream(1, "P01", Stream::Planner, 3));
        assert_ne!(a, stream(2, "P01", Stream::Trial, 3));
        assert_eq!(a, stream(1, "P01", Stream::Trial, 3));
        assert_eq!(trial(1, "P01", 3), a);
        assert_eq!(planner(1, "P01", 3), stream(1, "P01", Stream::Planner, 3));
    }

    #[test]
    fn fnv1a_matches_the_published_test_vectors() {
        // Fowler, Noll and Vo's test suite: FNV-1a 64 of "" and of "a".
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
