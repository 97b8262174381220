//! The open-file limit (`RLIMIT_NOFILE`): raised from its soft to its hard
//! value at start, and the connection cap derived from it.
//!
//! Through `libc` (already in the dependency tree, under tokio and others)
//! rather than the `rlimit` crate: it is two calls, and a new crate would be
//! one more thing to vet for them.

/// Connections are never capped above this by default: each open
/// connection costs its buffers (~10 KiB), so a hard limit of a million
/// files should not invite a million sockets.
pub const DEFAULT_CAP_CEILING: usize = 65_536;

/// Files kept free of connections for everything else the process opens:
/// the listener, standard streams, the language model's sockets, snapshot
/// and temporary files being written, `/proc` reads.
pub const BASE_HEADROOM: u64 = 64;

/// Raises the soft open-file limit to the hard one; returns the soft limit
/// now in force (`None` where it cannot be read).
pub fn raise() -> Option<u64> {
    let mut limit = current_limit()?;
    if limit.rlim_cur < limit.rlim_max {
        let raised = libc::rlimit {
            rlim_cur: limit.rlim_max,
            rlim_max: limit.rlim_max,
        };
        // SAFETY: setrlimit only reads the struct we pass by reference.
        if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &raised) } == 0 {
            limit.rlim_cur = limit.rlim_max;
        }
    }
    Some(limit.rlim_cur)
}

/// The soft open-file limit in force, unchanged (`None` where it cannot be
/// read).
pub fn current() -> Option<u64> {
    current_limit().map(|l| l.rlim_cur)
}

fn current_limit() -> Option<libc::rlimit> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes one rlimit into the struct we own.
    (unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) } == 0).then_some(limit)
}

/// The default connection cap under `nofile` open files when `reserved`
/// of them belong to the data directory: what is left after the headroom,
/// at least 1 and at most [`DEFAULT_CAP_CEILING`]. An unknown limit gets
/// the ceiling's share of the usual 1,024.
pub fn connection_cap(nofile: Option<u64>, reserved: u64) -> usize {
    let nofile = nofile.unwrap_or(1024);
    let free = nofile.saturating_sub(BASE_HEADROOM + reserved).max(1);
    usize::try_from(free).map_or(DEFAULT_CAP_CEILING, |f| f.min(DEFAULT_CAP_CEILING))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_leaves_headroom_and_stays_within_its_bounds() {
        assert_eq!(connection_cap(Some(1024), 100), 1024 - 64 - 100);
        assert_eq!(connection_cap(Some(10), 100), 1);
        assert_eq!(connection_cap(Some(u64::MAX), 0), DEFAULT_CAP_CEILING);
        assert_eq!(connection_cap(None, 0), 1024 - 64);
    }

    #[test]
    fn raising_reaches_the_hard_limit_or_keeps_the_soft_one() {
        let before = current().expect("the limit is readable");
        let after = raise().expect("the limit is readable");
        assert!(after >= before);
        assert_eq!(current(), Some(after));
    }
}
