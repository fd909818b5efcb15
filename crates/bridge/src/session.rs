//! Session numbers: drawn once per process start, so the other side can tell a restart from a
//! late packet (docs/protocol.md §2). Not secret, only distinct.

use std::time::{SystemTime, UNIX_EPOCH};

/// A session number from the clock and the process id (never 0, which means "none").
pub fn new_session() -> u32 {
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    // SplitMix64 finaliser: nearby clocks and pids give unrelated numbers.
    let mut z = nanos ^ ((std::process::id() as u64) << 32);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z as u32).max(1)
}
