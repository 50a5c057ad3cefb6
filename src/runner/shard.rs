//! `--shard K/N`: splitting a campaign's cases over N machines. A case's shard follows from its
//! content hash alone, so it is the same whatever other cases the campaign has.

use crate::case::Case;
use sha2::{Digest, Sha256};

/// A `--shard K/N` selection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: u64,
    pub n: u64,
}

impl Shard {
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard `{s}`: expected K/N with 1 ≤ K ≤ N, e.g. 2/3");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Does the case belong to this shard? By its content hash alone, so a case lands in the
    /// same shard whatever other cases the campaign has.
    pub fn contains(&self, case: &Case) -> bool {
        shard_of(&case.hash, self.n) == self.k
    }
}

/// The 1-based shard of a case hash among `n` shards.
pub fn shard_of(hash: &str, n: u64) -> u64 {
    let prefix: String = hash.chars().take(16).collect();
    let h = u64::from_str_radix(&prefix, 16).unwrap_or_else(|_| {
        // Not hex (hand-made hashes in tests): hash the text.
        let d = Sha256::digest(hash.as_bytes());
        u64::from_be_bytes([d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7]])
    });
    h % n + 1
}
