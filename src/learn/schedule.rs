//! The linear schedule every learner's exploration (and M2AC's entropy
//! bonus) follows.

/// A value that moves linearly from `start` to `end` over the first
/// `fraction` of a run's episodes, then stays at `end`. A zero-length span
/// (`fraction · episodes` = 0) is at `end` from the first episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearSchedule {
    pub start: f64,
    pub end: f64,
    /// Fraction of the episodes the change takes, in [0, 1].
    pub fraction: f64,
}

impl LinearSchedule {
    /// How far the change has gone after `episode` of `episodes` episodes
    /// (0-based), in [0, 1].
    pub fn progress(&self, episode: usize, episodes: usize) -> f64 {
        let span = self.fraction * episodes as f64;
        if span > 0.0 {
            (episode as f64 / span).min(1.0)
        } else {
            1.0
        }
    }

    /// The value during `episode` of `episodes` episodes (0-based).
    pub fn at(&self, episode: usize, episodes: usize) -> f64 {
        self.start + (self.end - self.start) * self.progress(episode, episodes)
    }
}

/// Red's and Blue's exploration rates during `episode` of `episodes`, each
/// linear from its (start, end) over the same `fraction` (the LP learners).
pub fn epsilon_pair(
    red: (f64, f64),
    blue: (f64, f64),
    fraction: f64,
    episode: usize,
    episodes: usize,
) -> (f64, f64) {
    let at = |(start, end)| {
        LinearSchedule {
            start,
            end,
            fraction,
        }
        .at(episode, episodes)
    };
    (at(red), at(blue))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_then_constant_and_zero_span_at_end() {
        let s = LinearSchedule {
            start: 1.0,
            end: 0.0,
            fraction: 0.5,
        };
        assert_eq!(s.at(0, 100), 1.0);
        assert_eq!(s.at(25, 100), 0.5);
        assert_eq!(s.at(50, 100), 0.0);
        assert_eq!(s.at(99, 100), 0.0);
        let instant = LinearSchedule { fraction: 0.0, ..s };
        assert_eq!(instant.at(0, 100), 0.0);
        // A span shorter than one episode: start, then end.
        let short = LinearSchedule {
            fraction: 0.001,
            ..s
        };
        assert_eq!((short.at(0, 100), short.at(1, 100)), (1.0, 0.0));
    }
}
