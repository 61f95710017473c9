//! Time for the wall-clock budget, behind a trait so that tests can drive a deadline with a
//! fake clock and stay deterministic.

use std::cell::Cell;
use std::time::Instant;

/// Seconds since some fixed origin. Only differences are used.
pub trait Clock {
    fn now(&self) -> f64;
}

/// The real monotonic clock.
#[derive(Clone, Copy, Debug)]
pub struct WallClock {
    origin: Instant,
}

impl Default for WallClock {
    fn default() -> Self {
        Self {
            origin: Instant::now(),
        }
    }
}

impl Clock for WallClock {
    fn now(&self) -> f64 {
        self.origin.elapsed().as_secs_f64()
    }
}

/// A clock that advances by a fixed `tick` every time it is read: a deadline of `T` seconds
/// then stops a search after about `T / tick` queries, the same number on every machine.
#[derive(Clone, Debug)]
pub struct TickClock {
    t: Cell<f64>,
    tick: f64,
}

impl TickClock {
    pub fn new(tick: f64) -> Self {
        Self {
            t: Cell::new(0.0),
            tick,
        }
    }
}

impl Clock for TickClock {
    fn now(&self) -> f64 {
        let t = self.t.get();
        self.t.set(t + self.tick);
        t
    }
}

/// CPU time of the calling thread (`CLOCK_THREAD_CPUTIME_ID` on Linux and macOS). On a machine
/// shared with other work this measures what the search itself cost, so budgets and throughput
/// figures mean "per core" rather than "per share of a busy core".
/// Falls back to the wall clock where the system has no thread CPU clock (Windows, or a call
/// that fails).
#[derive(Clone, Copy, Debug, Default)]
pub struct ThreadCpuClock {
    fallback: WallClock,
}

impl Clock for ThreadCpuClock {
    fn now(&self) -> f64 {
        thread_cpu_s().unwrap_or_else(|| self.fallback.now())
    }
}

#[cfg(unix)]
fn thread_cpu_s() -> Option<f64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the call only writes into it.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
}

#[cfg(not(unix))]
fn thread_cpu_s() -> Option<f64> {
    None
}
