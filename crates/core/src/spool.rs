//! A growing sequence of f64 values whose older chunks move to a temporary file once the values
//! held in memory pass a budget, so an hour-long recording costs a bounded amount of memory.
//!
//! Values are stored bit for bit (little-endian bytes of each f64), so a spilled value reads back
//! exactly as it was pushed. The newest chunks stay in memory (analyses mostly read the end of a
//! run); a spilled chunk is read back on demand. When the temporary file cannot be written, the
//! chunk simply stays in memory: nothing is lost, only the budget is exceeded.

use std::borrow::Cow;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::sync::{Arc, Mutex};

/// Values per chunk, about 256 KiB (rounded down to whole units).
const CHUNK_VALUES: usize = 32 * 1024;

/// Where a finished chunk lives.
#[derive(Debug, Clone)]
enum Chunk {
    /// Held in memory.
    Resident(Vec<f64>),
    /// In the spill file at this byte offset, this many values long.
    Spilled { offset: u64, len: usize },
}

/// The temporary file chunks spill to; shared by clones (spilled chunks never change).
#[derive(Debug)]
struct SpillFile {
    file: Mutex<File>,
    end: Mutex<u64>,
    #[cfg_attr(unix, allow(dead_code))]
    path: std::path::PathBuf,
}

impl SpillFile {
    fn create() -> std::io::Result<Self> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!(".somalab-spool-{}-{n}.bin", std::process::id()));
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&path)?;
        // On Unix the open handle keeps the file alive: unlinking it now means a killed run
        // leaves nothing behind.
        #[cfg(unix)]
        std::fs::remove_file(&path)?;
        Ok(Self {
            file: Mutex::new(file),
            end: Mutex::new(0),
            path,
        })
    }

    fn append(&self, values: &[f64]) -> std::io::Result<u64> {
        let mut bytes = Vec::with_capacity(values.len() * 8);
        for v in values {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let mut end = self.end.lock().unwrap_or_else(|e| e.into_inner());
        let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
        let offset = *end;
        file.seek(SeekFrom::Start(offset))?;
        file.write_all(&bytes)?;
        *end += bytes.len() as u64;
        Ok(offset)
    }

    fn read(&self, offset: u64, len: usize) -> std::io::Result<Vec<f64>> {
        let mut bytes = vec![0u8; len * 8];
        {
            let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
            file.seek(SeekFrom::Start(offset))?;
            file.read_exact(&mut bytes)?;
        }
        Ok(bytes
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect())
    }
}

#[cfg(not(unix))]
impl Drop for SpillFile {
    fn drop(&mut self) {
        // The file was created by this process for this spool alone.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// A sequence of f64 values in units of `unit` values (a recorded row, a matrix snapshot); at
/// most about `budget` values of finished chunks stay in memory.
#[derive(Debug, Clone)]
pub struct Spool {
    unit: usize,
    chunk_len: usize,
    budget: usize,
    chunks: Vec<Chunk>,
    resident: usize,
    tail: Vec<f64>,
    file: Option<Arc<SpillFile>>,
    len: usize,
}

impl Default for Spool {
    fn default() -> Self {
        Self::new(1, usize::MAX)
    }
}

impl PartialEq for Spool {
    fn eq(&self, other: &Self) -> bool {
        self.len == other.len
            && self.unit == other.unit
            && (0..self.len / self.unit.max(1))
                .all(|k| self.unit_at(k).as_ref() == other.unit_at(k).as_ref())
    }
}

impl Spool {
    /// An empty spool of units of `unit` values that keeps about `budget` values in memory
    /// (`usize::MAX`: never spills).
    pub fn new(unit: usize, budget: usize) -> Self {
        let unit = unit.max(1);
        let chunk_len = (CHUNK_VALUES / unit).max(1) * unit;
        Self {
            unit,
            chunk_len,
            budget,
            chunks: Vec::new(),
            resident: 0,
            tail: Vec::new(),
            file: None,
            len: 0,
        }
    }

    /// An in-memory spool holding `values`.
    pub fn from_vec(unit: usize, values: Vec<f64>) -> Self {
        let mut s = Self::new(unit, usize::MAX);
        s.extend(&values);
        s
    }

    /// Values of finished chunks kept in memory before older ones spill.
    pub fn budget(&self) -> usize {
        self.budget
    }

    /// Values per unit.
    pub fn unit(&self) -> usize {
        self.unit
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no value was pushed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of whole units.
    pub fn units(&self) -> usize {
        self.len / self.unit
    }

    /// Bytes of values held in memory now (finished chunks and the one being filled).
    pub fn resident_bytes(&self) -> usize {
        (self.resident + self.tail.len()) * 8
    }

    /// Reserves memory for `values` more values, up to one chunk (the rest may spill).
    pub fn reserve(&mut self, values: usize) {
        let want = values.min(self.chunk_len.saturating_sub(self.tail.len()));
        self.tail.reserve_exact(want);
    }

    /// Appends values (any number; units are counted from the start).
    pub fn extend(&mut self, values: &[f64]) {
        let mut rest = values;
        while !rest.is_empty() {
            let room = self.chunk_len - self.tail.len();
            let take = room.min(rest.len());
            self.tail.extend_from_slice(&rest[..take]);
            self.len += take;
            rest = &rest[take..];
            if self.tail.len() == self.chunk_len {
                self.finish_chunk();
            }
        }
    }

    /// Appends one value.
    pub fn push(&mut self, value: f64) {
        self.extend(std::slice::from_ref(&value));
    }

    fn finish_chunk(&mut self) {
        let full = std::mem::replace(&mut self.tail, Vec::with_capacity(self.chunk_len));
        self.resident += full.len();
        self.chunks.push(Chunk::Resident(full));
        // Spill the oldest resident chunks while over budget, keeping the newest in memory.
        let mut k = 0;
        while self.resident > self.budget && k + 1 < self.chunks.len() {
            if let Chunk::Resident(values) = &self.chunks[k] {
                if self.file.is_none() {
                    self.file = SpillFile::create().ok().map(Arc::new);
                }
                let Some(offset) = self.file.as_ref().and_then(|f| f.append(values).ok()) else {
                    return;
                };
                let len = values.len();
                self.resident -= len;
                self.chunks[k] = Chunk::Spilled { offset, len };
            }
            k += 1;
        }
    }

    fn chunk(&self, c: usize) -> Cow<'_, [f64]> {
        match self.chunks.get(c) {
            Some(Chunk::Resident(v)) => Cow::Borrowed(v),
            Some(Chunk::Spilled { offset, len }) => {
                let file = self.file.as_ref().expect("a spilled chunk has a file");
                // A spill file this process wrote and holds open: a failed read is a broken
                // machine, not a user error.
                Cow::Owned(
                    file.read(*offset, *len)
                        .unwrap_or_else(|e| panic!("reading back the recording's spill file: {e}")),
                )
            }
            None => Cow::Borrowed(&self.tail),
        }
    }

    /// Every value in order, chunk by chunk (each chunk holds whole units).
    pub fn chunks(&self) -> impl Iterator<Item = Cow<'_, [f64]>> + '_ {
        (0..=self.chunks.len())
            .map(|c| self.chunk(c))
            .filter(|c| !c.is_empty())
    }

    /// Values `i .. i + n`, all within one chunk; a spilled chunk reads only those.
    fn range(&self, i: usize, n: usize) -> Cow<'_, [f64]> {
        let (c, j) = (i / self.chunk_len, i % self.chunk_len);
        match self.chunks.get(c) {
            Some(Chunk::Resident(v)) => Cow::Borrowed(&v[j..j + n]),
            Some(Chunk::Spilled { offset, .. }) => {
                let file = self.file.as_ref().expect("a spilled chunk has a file");
                Cow::Owned(
                    file.read(offset + 8 * j as u64, n)
                        .unwrap_or_else(|e| panic!("reading back the recording's spill file: {e}")),
                )
            }
            None => Cow::Borrowed(&self.tail[j..j + n]),
        }
    }

    /// Unit `k` (values `k·unit .. (k+1)·unit`).
    pub fn unit_at(&self, k: usize) -> Cow<'_, [f64]> {
        self.range(k * self.unit, self.unit)
    }

    /// Value `i`.
    pub fn get(&self, i: usize) -> f64 {
        self.range(i, 1)[0]
    }

    /// Visits units `from..to` in order, reading each spilled chunk once.
    pub fn for_units(&self, from: usize, to: usize, mut f: impl FnMut(usize, &[f64])) {
        let per_chunk = self.chunk_len / self.unit;
        let to = to.min(self.units());
        let mut k = from;
        while k < to {
            let c = k / per_chunk;
            let chunk = self.chunk(c);
            let end = ((c + 1) * per_chunk).min(to);
            for u in k..end {
                let i = (u - c * per_chunk) * self.unit;
                f(u, &chunk[i..i + self.unit]);
            }
            k = end;
        }
    }

    /// All values in one vector (for front-ends that hand the whole record to a user).
    pub fn to_vec(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.len);
        for c in self.chunks() {
            out.extend_from_slice(&c);
        }
        out
    }

    /// Whether any chunk lives in the spill file.
    pub fn spilled(&self) -> bool {
        self.chunks
            .iter()
            .any(|c| matches!(c, Chunk::Spilled { .. }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spilled_values_read_back_bit_for_bit() {
        let unit = 7;
        let mut s = Spool::new(unit, 3 * CHUNK_VALUES);
        let n = 10 * CHUNK_VALUES + 5 * unit;
        // Awkward values: signed zero, subnormal, NaN payload, infinities.
        let special = [-0.0, 5e-324, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        let value = |i: usize| {
            if i % 1000 < special.len() {
                special[i % 1000]
            } else {
                (i as f64).sin() * 1e3
            }
        };
        for i in 0..n {
            s.push(value(i));
        }
        assert!(s.spilled());
        assert!(s.resident_bytes() <= 8 * (3 * CHUNK_VALUES + 2 * s.chunk_len));
        assert_eq!(s.len(), n);
        let all = s.to_vec();
        for (i, v) in all.iter().enumerate() {
            assert_eq!(v.to_bits(), value(i).to_bits(), "value {i}");
        }
        for k in [0, 1, s.units() / 2, s.units() - 1] {
            let u = s.unit_at(k);
            for (j, v) in u.iter().enumerate() {
                assert_eq!(v.to_bits(), value(k * unit + j).to_bits());
            }
        }
        assert_eq!(s.get(12345).to_bits(), value(12345).to_bits());
        let mut seen = 0;
        s.for_units(3, s.units(), |k, u| {
            assert_eq!(u[0].to_bits(), value(k * unit).to_bits());
            seen += 1;
        });
        assert_eq!(seen, s.units() - 3);
        // A clone shares the spilled chunks and compares equal.
        let c = s.clone();
        assert_eq!(c.to_vec().len(), n);
        assert!(c
            .unit_at(0)
            .iter()
            .zip(s.unit_at(0).iter())
            .all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn an_unlimited_spool_stays_in_memory() {
        let mut s = Spool::new(3, usize::MAX);
        for i in 0..(5 * CHUNK_VALUES) {
            s.push(i as f64);
        }
        assert!(!s.spilled());
        assert_eq!(s.units(), 5 * CHUNK_VALUES / 3);
        assert_eq!(s, Spool::from_vec(3, s.to_vec()));
    }
}
