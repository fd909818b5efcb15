//! Filling a [`Recording`] tick by tick: channel rows every `decimate` ticks, the brain's
//! inspectables every `matrix_every` ticks. Shared by the in-process loop and the network
//! bridge, so both write the same record from the same values.

use crate::brain::Brain;
use crate::experiment::RecordSpec;
use crate::inspect::Inspection;
use crate::record::{MatrixStream, Recording};

/// Builds a recording tick by tick; storage is reserved for `ticks_hint` ticks up front.
#[derive(Debug)]
pub struct Recorder {
    recording: Recording,
    row: Vec<f64>,
    decimate: u64,
    matrix_every: u64,
}

impl Recorder {
    /// A recorder of `channels` (time is column 0) and of the inspectables `spec` names that
    /// `brain` has; constants are copied now.
    pub fn new(
        channels: Vec<String>,
        spec: &RecordSpec,
        brain: &dyn Brain,
        ticks_hint: u64,
    ) -> Self {
        let decimate = spec.decimate.max(1) as u64;
        let matrix_every = spec.matrix_every.max(1) as u64;
        // The memory budget is shared in proportion to each stream's bytes per tick.
        let width = channels.len() + 1;
        let streams: Vec<(String, usize, usize)> = spec
            .matrices
            .iter()
            .filter_map(|name| brain.inspect(name).map(|v| (name, v.shape())))
            .map(|(name, (rows, cols))| (name.clone(), rows, cols))
            .collect();
        let row_rate = width as f64 / decimate as f64;
        let total_rate = row_rate
            + streams
                .iter()
                .map(|(_, r, c)| (r * c) as f64 / matrix_every as f64)
                .sum::<f64>();
        let share = |rate: f64| (spec.memory_bytes as f64 * rate / total_rate) as usize;
        let mut recording = Recording::with_budget(channels, share(row_rate));
        recording.reserve_rows((ticks_hint / decimate + 1) as usize);
        for (name, rows, cols) in streams {
            let k = (ticks_hint / matrix_every + 1) as usize;
            let rate = (rows * cols) as f64 / matrix_every as f64;
            let mut stream = MatrixStream::new(name, rows, cols, share(rate));
            stream.times.reserve_exact(k);
            stream.data.reserve(k * rows * cols);
            recording.matrices.push(stream);
        }
        for name in &spec.constants {
            if let Some(view) = brain.inspect(name) {
                let (rows, cols) = view.shape();
                let mut data = vec![0.0; view.len()];
                view.copy_to(&mut data);
                recording.constants.push(MatrixStream::from_vec(
                    name.clone(),
                    rows,
                    cols,
                    vec![0.0],
                    data,
                ));
            }
        }
        let width = recording.columns.len();
        Self {
            recording,
            row: vec![0.0; width],
            decimate,
            matrix_every,
        }
    }

    /// Whether tick `k` records a row (so a caller reads what only rows need, such as probes,
    /// only then).
    pub fn row_due(&self, k: u64) -> bool {
        k % self.decimate == 0
    }

    /// Records tick `k` at time `t`: the row `t, parts…` when a row is due, the brain's
    /// inspectables when a snapshot is due. The parts must fill the row exactly.
    pub fn tick(&mut self, k: u64, t: f64, parts: &[&[f64]], brain: &dyn Brain) {
        if self.row_due(k) {
            self.row[0] = t;
            let mut at = 1;
            for p in parts {
                self.row[at..at + p.len()].copy_from_slice(p);
                at += p.len();
            }
            debug_assert_eq!(at, self.row.len());
            self.recording.push_row(&self.row);
        }
        if k % self.matrix_every == 0 {
            for stream in self.recording.matrices.iter_mut() {
                match brain.inspect(&stream.name) {
                    Some(Inspection::Matrix { data, .. }) | Some(Inspection::Vector(data)) => {
                        stream.push(t, data);
                    }
                    Some(Inspection::Scalar(x)) => stream.push(t, &[x]),
                    None => {}
                }
            }
        }
    }

    /// The recording so far.
    pub fn recording(&self) -> &Recording {
        &self.recording
    }

    /// The finished recording.
    pub fn finish(self) -> Recording {
        self.recording
    }
}
