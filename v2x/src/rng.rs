//! Seeds and random streams.
//!
//! One case of the SIL gets one seed ([`case_seed`]); every stage that draws random numbers
//! gets its own stream of that seed ([`stream`]). The streams are independent ChaCha
//! keystreams, so changing one stage's parameters (and so how many numbers it draws) never
//! shifts another stage's draws: a sweep over, say, the channel's transmit power sees the
//! same GNSS errors and the same generation phases in every point (common random numbers).
//!
//! Nothing here reads a clock or a global: the same seed gives the same draws on every
//! machine and with any thread count.

use rand::SeedableRng;

/// The seedable generator every model takes: ChaCha with 8 rounds (`rand_chacha`), a
/// portable, reproducible generator with 2^64 independent streams per key.
pub type Rng = rand_chacha::ChaCha8Rng;

/// The increment of splitmix64 (2^64 / φ, odd).
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// The splitmix64 output function (Steele, Lea & Flood, "Fast splittable pseudorandom
/// number generators", OOPSLA 2014; constants of Vigna's `splitmix64.c`): a bijection on
/// `u64` with full avalanche.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Derives a case's seed from a base seed and the parts that identify the case.
///
/// A splitmix64-style fold: `h₀ = mix(base + γ)`, then for each part `hᵢ = mix((hᵢ₋₁ + γ) ⊕
/// partᵢ)`, where `mix` is the splitmix64 finaliser and γ its golden-ratio increment. Since
/// `mix` is a bijection, two part lists that differ in one element give different seeds, the
/// order of the parts matters, and `[]`, `[0]` and `[0, 0]` all differ. The SIL passes (profile
/// seed, scenario id, the speeds' `f64::to_bits`, impact, seed index).
pub fn case_seed(base: u64, parts: &[u64]) -> u64 {
    parts.iter().fold(mix64(base.wrapping_add(GAMMA)), |h, &p| {
        mix64(h.wrapping_add(GAMMA) ^ p)
    })
}

/// The stages that draw random numbers, one stream each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stream {
    /// Which stations are V2X-equipped (market penetration).
    Equipped,
    /// Each station's CAM check phase (`first_check_ms` of the generator).
    Phase,
    /// The sender's GNSS error processes.
    Gnss,
    /// Packet loss and shadowing. [`crate::channel::Channel`] derives its latency draws from a
    /// sibling stream of this one itself, so no separate latency stream is needed.
    Channel,
    /// An attacker station's draws ([`crate::attack::Attacker`]): what it picks per
    /// encounter, and (on a sibling stream) what it draws per message.
    Attack,
    /// The roadside unit's sensor: whether each target in view is detected in an update.
    RsuDetection,
    /// The roadside sensor's measurement errors (position, velocity, heading).
    RsuNoise,
    /// The roadside sensor's ghost objects: when they appear and how they move.
    RsuGhost,
    /// The roadside sensor's clutter: parked cars reported as moving objects.
    RsuClutter,
    /// The collective perception service's object ids.
    RsuIds,
    /// The roadside unit's radio channel (loss, and latency on its sibling stream).
    RsuChannel,
    /// The roadside unit's phases: its sensor's first update and its service's first check.
    RsuPhase,
}

impl Stream {
    /// The ChaCha stream id. Kept below 2^63: ids with the top bit set are reserved for
    /// streams a model derives from its own (see [`sibling`]).
    const fn id(self) -> u64 {
        match self {
            Stream::Equipped => 1,
            Stream::Phase => 2,
            Stream::Gnss => 3,
            Stream::Channel => 4,
            Stream::Attack => 5,
            // Added after the CAM chain's streams: those keep their numbers (and draws).
            Stream::RsuDetection => 6,
            Stream::RsuNoise => 7,
            Stream::RsuGhost => 8,
            Stream::RsuClutter => 9,
            Stream::RsuIds => 10,
            Stream::RsuChannel => 11,
            Stream::RsuPhase => 12,
        }
    }
}

/// The generator of stage `s` for a case seed: ChaCha8 keyed by `seed` (expanded by
/// `SeedableRng::seed_from_u64`) on the stream id of `s`, at word position 0.
pub fn stream(seed: u64, s: Stream) -> Rng {
    let mut rng = Rng::seed_from_u64(seed);
    rng.set_stream(s.id());
    rng
}

/// A second, independent generator derived from `rng`: the same key on the stream id with
/// the top bit flipped, from word position 0. It does not depend on how far `rng` has been
/// advanced, and its draws never overlap `rng`'s or those of any [`stream`].
pub(crate) fn sibling(rng: &Rng) -> Rng {
    let mut s = rng.clone();
    s.set_stream(rng.get_stream() ^ (1 << 63));
    s.set_word_pos(0);
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn draws(mut r: Rng) -> Vec<u64> {
        (0..64).map(|_| r.random::<u64>()).collect()
    }

    #[test]
    fn same_seed_same_draws() {
        assert_eq!(
            draws(stream(42, Stream::Gnss)),
            draws(stream(42, Stream::Gnss))
        );
    }

    #[test]
    fn streams_and_seeds_differ() {
        let all = [
            Stream::Equipped,
            Stream::Phase,
            Stream::Gnss,
            Stream::Channel,
            Stream::Attack,
            Stream::RsuDetection,
            Stream::RsuNoise,
            Stream::RsuGhost,
            Stream::RsuClutter,
            Stream::RsuIds,
            Stream::RsuChannel,
            Stream::RsuPhase,
        ];
        let mut seen: Vec<Vec<u64>> = all.iter().map(|&s| draws(stream(7, s))).collect();
        seen.push(draws(stream(8, Stream::Gnss)));
        seen.push(draws(sibling(&stream(7, Stream::Channel))));
        for i in 0..seen.len() {
            for j in i + 1..seen.len() {
                assert_ne!(seen[i], seen[j], "{i} vs {j}");
            }
        }
    }

    #[test]
    fn sibling_does_not_depend_on_position() {
        let fresh = stream(3, Stream::Channel);
        let mut advanced = fresh.clone();
        let _ = advanced.random::<u64>();
        assert_eq!(draws(sibling(&fresh)), draws(sibling(&advanced)));
    }

    #[test]
    fn case_seed_is_a_fold() {
        let speeds = [13.9f64.to_bits(), 8.3f64.to_bits()];
        let a = case_seed(1, &[5, speeds[0], speeds[1], 0, 0]);
        assert_eq!(a, case_seed(1, &[5, speeds[0], speeds[1], 0, 0]));
        assert_ne!(a, case_seed(1, &[5, speeds[1], speeds[0], 0, 0]));
        assert_ne!(a, case_seed(2, &[5, speeds[0], speeds[1], 0, 0]));
        assert_ne!(a, case_seed(1, &[5, speeds[0], speeds[1], 0, 1]));
        let (e, z, zz) = (case_seed(9, &[]), case_seed(9, &[0]), case_seed(9, &[0, 0]));
        assert!(e != z && z != zz && e != zz);
        // Pinned: the SIL's seeds must not change silently between versions.
        assert_eq!(case_seed(0, &[]), mix64(GAMMA));
    }

    #[test]
    fn generator_output_is_pinned() {
        // If rand_chacha changed its output, every recorded SIL result would change.
        assert_eq!(
            stream(0, Stream::Equipped).random::<u64>(),
            0xc16a_7b0f_c8d4_8f13
        );
        assert_eq!(case_seed(0, &[1, 2]), 0xf4f3_7357_1b7f_eb84);
        // The CAM chain's streams keep their ids when streams are added.
        let ids = [
            Stream::Equipped,
            Stream::Phase,
            Stream::Gnss,
            Stream::Channel,
            Stream::Attack,
        ]
        .map(Stream::id);
        assert_eq!(ids, [1, 2, 3, 4, 5]);
    }
}
