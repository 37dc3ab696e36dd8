//! Which run this is, and the one recipe every random stream comes from.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

/// The random identity of one run: the scenario's (or `--seed`'s) seed and
/// the trial's index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Trial {
    pub seed: u64,
    pub index: u64,
}

impl Trial {
    pub fn new(seed: u64, index: u64) -> Self {
        Self { seed, index }
    }

    /// This trial's stream for `part`.
    pub fn rng(&self, part: Stream) -> ChaCha8Rng {
        substream(self.seed, self.index, part)
    }
}

/// The parts that draw random numbers, each from a stream of its own, so that
/// adding or switching one part changes no other part's numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The paper's direct-state sensor.
    StateSensor,
    /// Tread odometry.
    Odometry,
    /// The n-th virtual IMU of the experiment.
    Imu(u32),
    /// The draws of the n-th IMU's faults (its extra noise).
    ImuFault(u32),
    /// A navigation trial's GPS receiver.
    Gps,
    /// The error of a navigation trial's initial estimate.
    NavInitial,
}

impl Stream {
    /// The key's offset from the seed. The state sensor's is 0, so its
    /// numbers are those of `ChaCha8Rng::seed_from_u64(seed)` (Table 2's
    /// figures were made so); the others are the ASCII of a name.
    fn key(self) -> u64 {
        match self {
            Stream::StateSensor => 0,
            Stream::Odometry => u64::from_be_bytes(*b"odometry"),
            Stream::Imu(n) => u64::from_be_bytes(*b"imu_bear").wrapping_add(u64::from(n)),
            Stream::ImuFault(n) => u64::from_be_bytes(*b"imufault").wrapping_add(u64::from(n)),
            Stream::Gps => u64::from_be_bytes(*b"gps_rcvr"),
            Stream::NavInitial => u64::from_be_bytes(*b"nav_init"),
        }
    }
}

/// The stream of `part` in trial `trial`: the seed (mixed with the part's
/// key) picks the ChaCha8 key, the trial the ChaCha8 stream. Every part's
/// trial `i` sees the same numbers in every variant (common random
/// numbers), so variants compare pairwise.
pub fn substream(seed: u64, trial: u64, part: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ part.key());
    rng.set_stream(trial);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::Rng;

    #[test]
    fn streams_differ_by_part_and_trial_and_repeat_exactly() {
        let draw = |seed, trial, part| substream(seed, trial, part).next_u64();
        assert_eq!(draw(7, 3, Stream::Odometry), draw(7, 3, Stream::Odometry));
        let all = [
            draw(7, 3, Stream::StateSensor),
            draw(7, 3, Stream::Odometry),
            draw(7, 3, Stream::Imu(0)),
            draw(7, 3, Stream::Imu(1)),
            draw(7, 3, Stream::ImuFault(0)),
            draw(7, 3, Stream::ImuFault(1)),
            draw(7, 3, Stream::Gps),
            draw(7, 3, Stream::NavInitial),
            draw(7, 4, Stream::StateSensor),
            draw(8, 3, Stream::StateSensor),
        ];
        for (i, a) in all.iter().enumerate() {
            assert!(all[..i].iter().all(|b| b != a), "stream {i} repeats another");
        }
        // The historical keys: the figures in README.md and docs/ were drawn from these.
        assert_eq!(u64::from_be_bytes(*b"odometry"), 0x6f64_6f6d_6574_7279);
        assert_eq!(u64::from_be_bytes(*b"imu_bear"), 0x696d_755f_6265_6172);
        let mut plain = ChaCha8Rng::seed_from_u64(7);
        assert_eq!(draw(7, 0, Stream::StateSensor), plain.next_u64());
    }
}
