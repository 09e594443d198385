//! What this process may use, and how a request too large is refused instead of aborting: the
//! process limits (`/proc/self/limits`: the file size for the writers, the address space), the
//! memory this process may use ([`memory_limit`]), an estimate checked against it
//! (`check_memory`), fallible reservation of the large buffers (`try_vec`,
//! `try_collect`, `try_copy`), and the one out-of-memory error, [`MemoryError`].
//!
//! A leaf: it depends on nothing else in the crate.

use thiserror::Error;

/// The soft limit of `Max <what>` in `/proc/self/limits`, in its unit; `None` when unlimited
/// or unknown.
pub fn process_limit(what: &str) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = text.lines().find(|l| l.starts_with(what))?;
    let soft = line[what.len()..].split_whitespace().next()?;
    soft.parse().ok()
}

/// The file-size limit in bytes (`ulimit -f`), if any.
pub fn file_size_limit() -> Option<u64> {
    process_limit("Max file size")
}

/// The memory this process may still use, in bytes, and which limit that is: the smaller of
/// the memory available on the machine (`MemAvailable` of `/proc/meminfo`) and what the
/// address-space limit (`ulimit -v`, `/proc/self/limits`) leaves above the process's
/// present size (`VmSize` of `/proc/self/status`); `KMG_MEMORY_LIMIT` (bytes) instead when it
/// is set. `None` where neither can be read.
pub fn memory_limit() -> Option<(u64, String)> {
    if let Some(v) = std::env::var("KMG_MEMORY_LIMIT")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
    {
        return Some((v, "KMG_MEMORY_LIMIT".to_owned()));
    }
    let kib = |file: &str, key: &str| -> Option<u64> {
        let text = std::fs::read_to_string(file).ok()?;
        let line = text.lines().find(|l| l.starts_with(key))?;
        let v: u64 = line[key.len()..].split_whitespace().next()?.parse().ok()?;
        Some(v.saturating_mul(1024))
    };
    let available = kib("/proc/meminfo", "MemAvailable:")
        .map(|v| (v, "the memory available on this machine".to_owned()));
    let address = process_limit("Max address space").map(|limit| {
        let used = kib("/proc/self/status", "VmSize:").unwrap_or(0);
        (
            limit.saturating_sub(used),
            format!(
                "what the address-space limit (ulimit -v, {}) leaves",
                mib(limit)
            ),
        )
    });
    match (available, address) {
        (Some(a), Some(b)) => Some(if b.0 < a.0 { b } else { a }),
        (a, b) => a.or(b),
    }
}

/// A request that needs more memory than the process may use: refused before it starts (or
/// when a fallible reservation of its large buffers fails), with the estimate and the limit.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "{what} needs about {} of memory, more than {limit_name} ({}); {advice}",
    mib(*needed),
    mib(*limit)
)]
pub struct MemoryError {
    /// What was asked for, e.g. `--refine 8 of 12 000 triangles`.
    pub what: String,
    /// Bytes the request needs (an estimate of its peak).
    pub needed: u64,
    /// Bytes the process may use.
    pub limit: u64,
    /// Which limit: the memory available, the address-space limit (`ulimit -v`) …
    pub limit_name: String,
    /// What to do instead.
    pub advice: String,
}

impl MemoryError {
    /// The error of a reservation of `bytes` that failed, for `what` (whose whole estimate is
    /// `needed`), below a known `limit` (or, unknown, the reservation itself).
    pub(crate) fn reservation(
        what: String,
        needed: u64,
        bytes: u64,
        limit: Option<u64>,
        advice: String,
    ) -> Self {
        MemoryError {
            what,
            needed,
            limit: limit.unwrap_or(bytes),
            limit_name: format!(
                "what could be reserved (a reservation of {} failed)",
                mib(bytes)
            ),
            advice,
        }
    }
}

/// Bytes in MiB or GiB for messages.
pub fn mib(bytes: u64) -> String {
    if bytes >= 10 << 30 {
        format!("{:.1} GiB", bytes as f64 / (1u64 << 30) as f64)
    } else {
        format!("{:.0} MiB", (bytes as f64 / (1u64 << 20) as f64).ceil())
    }
}

/// The advice of a mesher request refused for memory.
const MESH_ADVICE: &str = "use a larger h0 or fewer refinement levels";

/// Refuses a request whose estimated memory `bytes` exceeds [`memory_limit`], naming the
/// estimate, the limit and what needs it. An estimate that is not finite is refused too.
pub(crate) fn check_memory(what: &str, bytes: f64) -> Result<(), MemoryError> {
    let (limit, limit_name) =
        memory_limit().unwrap_or((u64::MAX, "what this process may use".to_owned()));
    if !(bytes <= limit as f64) {
        return Err(MemoryError {
            what: what.to_owned(),
            needed: bytes as u64,
            limit,
            limit_name,
            advice: MESH_ADVICE.to_owned(),
        });
    }
    Ok(())
}

/// The bytes of `n` items of `T` (saturating).
fn bytes_of<T>(n: usize) -> u64 {
    (n as u64).saturating_mul(std::mem::size_of::<T>() as u64)
}

/// An empty vector with room for `n` elements, or an error naming the buffer and its size
/// when the allocation fails (instead of aborting the process).
pub(crate) fn try_vec<T>(what: &str, n: usize) -> Result<Vec<T>, MemoryError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        let bytes = bytes_of::<T>(n);
        MemoryError::reservation(
            what.to_owned(),
            bytes,
            bytes,
            memory_limit().map(|l| l.0),
            MESH_ADVICE.to_owned(),
        )
    })?;
    Ok(v)
}

/// The items of `items` in a vector reserved fallibly; `Err` holds the bytes asked for.
pub(crate) fn try_collect<T>(items: impl ExactSizeIterator<Item = T>) -> Result<Vec<T>, u64> {
    let mut out = Vec::new();
    out.try_reserve_exact(items.len())
        .map_err(|_| bytes_of::<T>(items.len()))?;
    out.extend(items);
    Ok(out)
}

/// A copy of `v` with room for `extra` more, reserved fallibly; `Err` holds the bytes asked for.
pub(crate) fn try_copy<T: Clone>(v: &[T], extra: usize) -> Result<Vec<T>, u64> {
    let n = v.len().saturating_add(extra);
    let mut out = Vec::new();
    out.try_reserve_exact(n).map_err(|_| bytes_of::<T>(n))?;
    out.extend_from_slice(v);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_estimates_above_the_limit_are_refused() {
        assert!(check_memory("test", 1024.0).is_ok());
        let e = check_memory("the start grid", 1e30)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("the start grid needs about") && e.contains("larger h0"),
            "{e}"
        );
        assert!(check_memory("a grid", f64::NAN).is_err());
        assert!(try_vec::<u64>("huge buffer", usize::MAX / 4).is_err());
        assert!(try_vec::<u64>("small buffer", 10).unwrap().capacity() >= 10);
        let e = try_vec::<u64>("huge buffer", usize::MAX / 4)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("huge buffer") && e.contains("could be reserved"),
            "{e}"
        );
    }

    #[test]
    fn fallible_collections_hold_their_items_or_the_bytes_asked_for() {
        assert_eq!(try_collect([1u8, 2, 3].into_iter()), Ok(vec![1, 2, 3]));
        let c = try_copy(&[1u32, 2], 3).unwrap();
        assert_eq!(c, [1, 2]);
        assert!(c.capacity() >= 5);
        assert_eq!(try_copy(&[0u64], usize::MAX), Err(u64::MAX));
    }

    #[test]
    fn sizes_read_in_mib_below_ten_gib_and_in_gib_above() {
        assert_eq!(mib(1), "1 MiB");
        assert_eq!(mib(3 << 20), "3 MiB");
        assert_eq!(mib(12 << 30), "12.0 GiB");
    }
}
