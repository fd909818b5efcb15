//! Versioned, self-describing brain snapshots. The file is JSON with a format tag, a version, the
//! brain kind, named matrices and scalars, and an FNV-1a checksum over the values, so that a
//! truncated or edited file is refused with a message instead of being loaded wrong.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// Format tag at the top of every snapshot file.
pub const SNAPSHOT_FORMAT: &str = "somalab-brain-snapshot";
/// Current snapshot version.
pub const SNAPSHOT_VERSION: u32 = 1;

/// A named row-major matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Array {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// `rows × cols` values.
    pub data: Vec<f64>,
}

/// A brain's learned state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Always [`SNAPSHOT_FORMAT`].
    pub format: String,
    /// Format version.
    pub version: u32,
    /// Brain kind (`dep` …).
    pub brain: String,
    /// Named matrices (`C`, `C_hat`, `M` …).
    pub arrays: BTreeMap<String, Array>,
    /// Named scalars (tick counter …).
    pub scalars: BTreeMap<String, f64>,
    /// Hex FNV-1a-64 over kind, names, shapes and value bits.
    pub checksum: String,
}

fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

impl Snapshot {
    /// A new snapshot of `brain` with the given arrays and scalars; the checksum is computed.
    pub fn new(
        brain: &str,
        arrays: BTreeMap<String, Array>,
        scalars: BTreeMap<String, f64>,
    ) -> Self {
        let mut s = Self {
            format: SNAPSHOT_FORMAT.into(),
            version: SNAPSHOT_VERSION,
            brain: brain.into(),
            arrays,
            scalars,
            checksum: String::new(),
        };
        s.checksum = s.compute_checksum();
        s
    }

    fn compute_checksum(&self) -> String {
        let mut h = fnv1a(self.brain.as_bytes(), 0xcbf2_9ce4_8422_2325);
        for (name, a) in &self.arrays {
            h = fnv1a(name.as_bytes(), h);
            h = fnv1a(&(a.rows as u64).to_le_bytes(), h);
            h = fnv1a(&(a.cols as u64).to_le_bytes(), h);
            for x in &a.data {
                h = fnv1a(&x.to_bits().to_le_bytes(), h);
            }
        }
        for (name, x) in &self.scalars {
            h = fnv1a(name.as_bytes(), h);
            h = fnv1a(&x.to_bits().to_le_bytes(), h);
        }
        format!("{h:016x}")
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses and validates snapshot text read from `file`.
    pub fn from_json(text: &str, file: &str) -> Result<Self, Error> {
        let bad = |reason: String| Error::BadFile {
            file: file.to_string(),
            reason,
        };
        let s: Snapshot = serde_json::from_str(text).map_err(|e| {
            bad(format!(
                "not a readable brain snapshot ({e}); store a new one with a `store` event"
            ))
        })?;
        if s.format != SNAPSHOT_FORMAT {
            return Err(bad(format!(
                "format is `{}`, expected `{SNAPSHOT_FORMAT}`",
                s.format
            )));
        }
        if s.version != SNAPSHOT_VERSION {
            return Err(bad(format!(
                "snapshot version {} is not supported (this somalab reads version {SNAPSHOT_VERSION})",
                s.version
            )));
        }
        for (name, a) in &s.arrays {
            if a.rows * a.cols != a.data.len() {
                return Err(bad(format!(
                    "array `{name}` claims {}×{} but holds {} values",
                    a.rows,
                    a.cols,
                    a.data.len()
                )));
            }
            if a.data.iter().any(|x| !x.is_finite()) {
                return Err(bad(format!("array `{name}` holds a non-finite value")));
            }
        }
        let expected = s.compute_checksum();
        if expected != s.checksum {
            return Err(bad(format!(
                "checksum mismatch (file says {}, contents give {expected}): the file was changed or damaged",
                s.checksum
            )));
        }
        Ok(s)
    }

    /// The array `name` with the given shape, or an error naming what is wrong.
    pub fn array(&self, name: &str, rows: usize, cols: usize) -> Result<&[f64], Error> {
        let a = self.arrays.get(name).ok_or_else(|| Error::BadFile {
            file: format!("snapshot of `{}`", self.brain),
            reason: format!("missing array `{name}`"),
        })?;
        if a.rows != rows || a.cols != cols {
            return Err(Error::BadFile {
                file: format!("snapshot of `{}`", self.brain),
                reason: format!(
                    "array `{name}` is {}×{}, this brain needs {rows}×{cols}",
                    a.rows, a.cols
                ),
            });
        }
        Ok(&a.data)
    }

    /// The finite scalar `name`, or an error naming what is wrong.
    pub fn scalar(&self, name: &str) -> Result<f64, Error> {
        match self.scalars.get(name) {
            Some(v) if v.is_finite() => Ok(*v),
            Some(v) => Err(Error::BadFile {
                file: format!("snapshot of `{}`", self.brain),
                reason: format!("scalar `{name}` is {v}"),
            }),
            None => Err(Error::BadFile {
                file: format!("snapshot of `{}`", self.brain),
                reason: format!("missing scalar `{name}`"),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot {
        let mut arrays = BTreeMap::new();
        arrays.insert(
            "C".to_string(),
            Array {
                rows: 1,
                cols: 2,
                data: vec![0.25, -1.5],
            },
        );
        let mut scalars = BTreeMap::new();
        scalars.insert("t".to_string(), 42.0);
        Snapshot::new("dep", arrays, scalars)
    }

    #[test]
    fn roundtrip_is_exact() {
        let s = sample();
        let back = Snapshot::from_json(&s.to_json(), "x.json").unwrap();
        assert_eq!(s, back);
    }

    #[test]
    fn corruption_is_detected() {
        let text = sample().to_json().replace("-1.5", "-1.25");
        let e = Snapshot::from_json(&text, "x.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("checksum"), "{e}");
        let truncated = &sample().to_json()[..40];
        let e = Snapshot::from_json(truncated, "x.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.json") && e.contains("not a readable"), "{e}");
    }

    #[test]
    fn wrong_shape_is_refused() {
        let s = sample();
        assert!(s.array("C", 1, 2).is_ok());
        assert!(s.array("C", 2, 1).is_err());
        assert!(s.array("D", 1, 2).is_err());
    }
}
