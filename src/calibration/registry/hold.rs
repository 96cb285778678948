//! Named points in a publish where it can be stopped, so that a test can
//! kill it in each state a crash can leave (lock held, version file half
//! written, version linked but not indexed, ...) instead of at random
//! moments: `SKINCAL_PUBLISH_HOLD_AT=<point>` makes the publish print
//! `publish: holding at <point>` to stderr when it gets there and wait,
//! doing nothing more, until it is killed. Unset (as in every real use) a
//! point costs one environment lookup.
//!
//! Hand-written rather than a fail-point crate: none is in the project's
//! dependency list, and six lines do what the kill test needs.

/// The environment variable naming the point to hold at.
pub const HOLD_ENV: &str = "SKINCAL_PUBLISH_HOLD_AT";

/// The points, in the order a publish reaches them.
pub const HOLD_POINTS: [&str; 6] = [
    "locked",
    "reconciled",
    "version-temp-written",
    "version-linked",
    "index-temp-written",
    "indexed",
];

/// Holds here, until killed, when [`HOLD_ENV`] names `point`.
pub(crate) fn reached(point: &str) {
    if std::env::var_os(HOLD_ENV).is_some_and(|v| v == point) {
        eprintln!("publish: holding at {point}");
        loop {
            std::thread::park();
        }
    }
}
