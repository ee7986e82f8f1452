//! Estimates of what a job will allocate, checked before allocating: a simulation, a picture or
//! a raster too large for the machine is refused with the size it needs, instead of aborting
//! the process when the allocation fails.

/// A job that needs more memory than the machine has.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{what} needs about {} of memory, more than the {} available on this machine",
    human(*needed),
    human(*limit)
)]
pub struct TooLarge {
    /// What would be allocated.
    pub what: String,
    /// Bytes needed.
    pub needed: f64,
    /// Bytes available.
    pub limit: f64,
}

/// Bytes assumed available where the system does not say (8 GiB).
const FALLBACK_LIMIT: f64 = 8.0 * GIB;
const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

/// Bytes this process may allocate: `MemAvailable` of `/proc/meminfo` (read by hand: the one
/// number needed does not justify a system-information crate), or 8 GiB where it is missing.
pub fn available() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find_map(|l| l.strip_prefix("MemAvailable:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        })
        .map_or(FALLBACK_LIMIT, |kib| kib * 1024.0)
}

/// Refuses `what` when it needs more than [`available`] bytes (`needed` may be infinite or NaN
/// for a size that overflows: refused too).
pub fn check(what: impl FnOnce() -> String, needed: f64) -> Result<(), TooLarge> {
    let limit = available();
    if needed.is_finite() && needed <= limit {
        return Ok(());
    }
    Err(TooLarge {
        what: what(),
        needed,
        limit,
    })
}

/// A byte count for people: `3.2 GiB`, `512 MiB`.
pub fn human(bytes: f64) -> String {
    if !bytes.is_finite() {
        return "more than can be counted".to_string();
    }
    let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = bytes;
    let mut k = 0;
    while v >= 1024.0 && k + 1 < units.len() {
        v /= 1024.0;
        k += 1;
    }
    if k + 1 == units.len() && v >= 1024.0 {
        return format!("{:.1e} B", bytes);
    }
    format!("{v:.1} {}", units[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_beyond_the_machine_are_refused_and_small_ones_pass() {
        assert!(check(|| "a byte".into(), 1.0).is_ok());
        let err = check(|| "a raster of 1e15 px".into(), 1e15).unwrap_err();
        assert!(err
            .to_string()
            .starts_with("a raster of 1e15 px needs about 909.5 TiB"));
        assert!(check(|| "overflow".into(), f64::INFINITY).is_err());
        assert!(check(|| "overflow".into(), f64::NAN).is_err());
        assert_eq!(human(1536.0), "1.5 KiB");
    }
}
