//! Seeds derived from seeds, for every run that must be reproducible from one number: SplitMix64
//! (Steele, Lea and Flood 2014; the finaliser of Vigna's `splitmix64.c`), so that nearby inputs
//! (participant 7 and 8, trial 3 and 4) get unrelated streams, and part k's seed does not depend
//! on what else runs.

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
}
