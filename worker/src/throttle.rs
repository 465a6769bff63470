//! Rate-limited warnings: a flood of bad messages must not flood the log. A [`Throttle`]
//! lets one line through per interval and counts the rest; the next line that gets through
//! says how many were suppressed since.

use std::sync::Mutex;
use std::time::{Duration, Instant};
use tracing::warn;

/// At most one warning per `interval` for one kind of event.
pub struct Throttle {
    interval: Duration,
    state: Mutex<ThrottleState>,
}

struct ThrottleState {
    last: Option<Instant>,
    suppressed: u64,
}

impl Throttle {
    pub const fn new(interval: Duration) -> Self {
        Self {
            interval,
            state: Mutex::new(ThrottleState {
                last: None,
                suppressed: 0,
            }),
        }
    }

    /// Logs `message()` unless a line went out less than the interval ago; returns whether
    /// it was logged.
    pub fn warn(&self, message: impl FnOnce() -> String) -> bool {
        let mut state = self.state.lock().unwrap_or_else(|p| p.into_inner());
        let now = Instant::now();
        if state
            .last
            .is_some_and(|t| now.duration_since(t) < self.interval)
        {
            state.suppressed += 1;
            return false;
        }
        let suppressed = std::mem::take(&mut state.suppressed);
        state.last = Some(now);
        drop(state);
        if suppressed > 0 {
            warn!("{} ({suppressed} more like it suppressed)", message());
        } else {
            warn!("{}", message());
        }
        true
    }

    /// Logs how many events were suppressed, if any were and the interval since the last
    /// line has passed: called periodically, so a flood that stops is still counted.
    pub fn flush(&self, what: &str) {
        let mut state = self.state.lock().unwrap_or_else(|p| p.into_inner());
        let due = state.last.is_none_or(|t| t.elapsed() >= self.interval);
        if state.suppressed == 0 || !due {
            return;
        }
        let suppressed = std::mem::take(&mut state.suppressed);
        state.last = Some(Instant::now());
        drop(state);
        warn!(
            "{suppressed} more {what} suppressed in the last {:?}",
            self.interval
        );
    }

    /// Events suppressed since the last line that went out.
    pub fn suppressed(&self) -> u64 {
        self.state
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .suppressed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_per_interval_and_the_rest_counted() {
        let throttle = Throttle::new(Duration::from_secs(3600));
        assert!(throttle.warn(|| "first".into()));
        for _ in 0..1000 {
            assert!(!throttle.warn(|| "flood".into()));
        }
        assert_eq!(throttle.suppressed(), 1000);
        throttle.flush("floods");
        assert_eq!(throttle.suppressed(), 1000, "not yet due");
        let quick = Throttle::new(Duration::ZERO);
        assert!(quick.warn(|| "a".into()));
        assert!(quick.warn(|| "b".into()));
        assert_eq!(quick.suppressed(), 0);
        let counted = Throttle::new(Duration::from_millis(1));
        counted.warn(|| "first".into());
        counted.warn(|| "suppressed".into());
        std::thread::sleep(Duration::from_millis(5));
        counted.flush("events");
        assert_eq!(counted.suppressed(), 0, "the count went out");
    }
}
