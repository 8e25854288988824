//! Parts of a sweep: the work units a [`Shard`] takes.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::Result;

/// Part `index` of `count` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which part, from 0.
    pub index: usize,
    /// How many parts.
    pub count: usize,
}

impl Shard {
    /// The whole sweep, in one part.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N`, `0 <= I < N`.
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = |message: &str| harness::Error::Argument {
            option: "--shard",
            value: text.to_string(),
            message: message.to_string(),
        };
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected I/N, e.g. 0/4 (I counts from 0)"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| bad(&format!("`{i}` is not a whole number")))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad(&format!("`{n}` is not a whole number")))?;
        if count == 0 {
            return Err(bad("N must be at least 1 (`0/1` is the whole sweep)").into());
        }
        let shard = Shard { index, count };
        shard.check().map_err(|_| {
            bad(&format!(
                "expected 0 <= I < N (I counts from 0: the parts of {count} are 0/{count} to {}/{count})",
                count.saturating_sub(1)
            ))
        })?;
        Ok(shard)
    }

    pub(super) fn check(&self) -> Result<()> {
        if self.count == 0 || self.index >= self.count {
            return Err(harness::Error::Argument {
                option: "--shard",
                value: format!("{}/{}", self.index, self.count),
                message: "expected 0 <= I < N".to_string(),
            }
            .into());
        }
        Ok(())
    }

    /// Whether work unit `index` belongs to this part.
    pub fn contains(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition() {
        assert_eq!(Shard::parse("0/4").unwrap(), Shard { index: 0, count: 4 });
        assert_eq!(
            Shard::parse(" 3 / 4 ").unwrap(),
            Shard { index: 3, count: 4 }
        );
        for bad in ["4/4", "1/0", "x/2", "1", "1/2/3", "-1/2", ""] {
            let err = Shard::parse(bad).unwrap_err().to_string();
            assert!(err.starts_with("--shard"), "{bad}: {err}");
            assert!(!err.contains('\n'), "{err}");
        }
        let parts: Vec<Shard> = (0..3).map(|index| Shard { index, count: 3 }).collect();
        for unit in 0..10 {
            assert_eq!(parts.iter().filter(|s| s.contains(unit)).count(), 1);
        }
    }
}
