//! `--shard I/N`: which slice of a study or a grid this process runs (docs/slurm.md).

use super::InputError;
use anyhow::Result;

/// `--shard I/N`, or the whole (one shard) without one.
pub fn shard_of(s: Option<&str>) -> Result<(u64, u64)> {
    s.map(parse_shard).transpose().map(|s| s.unwrap_or((0, 1)))
}

/// `I/N` with 1 ≤ I ≤ N ≤ 100 000: the 0-based slice and the count.
fn parse_shard(s: &str) -> Result<(u64, u64)> {
    let bad = || {
        InputError(format!(
            "--shard `{s}`: expected I/N with 1 ≤ I ≤ N ≤ 100000"
        ))
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (u64, u64) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || i > n || n > 100_000 {
        return Err(bad().into());
    }
    Ok((i - 1, n))
}
