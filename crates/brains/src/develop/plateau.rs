//! The plateau detector of docs/model/developmental.md §4.2: it fires when fewer than `min_new` new fields
//! appeared on the driving map in the last `window` trials, then restarts its window.

/// Growth-plateau detector.
#[derive(Debug, Clone, PartialEq)]
pub struct Plateau {
    /// Window W, trials.
    pub window: usize,
    /// New fields that count as growth within the window.
    pub min_new: usize,
    recent: Vec<usize>,
}

impl Plateau {
    /// A detector with window `window` and threshold `min_new`.
    pub fn new(window: usize, min_new: usize) -> Self {
        Self {
            window: window.max(1),
            min_new: min_new.max(1),
            recent: Vec::new(),
        }
    }

    /// Feeds one trial's count of new fields; true when the plateau is reached.
    pub fn update(&mut self, new_fields: usize) -> bool {
        self.recent.push(new_fields);
        if self.recent.len() > self.window {
            self.recent.remove(0);
        }
        if self.recent.len() == self.window && self.recent.iter().sum::<usize>() < self.min_new {
            self.recent.clear();
            return true;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fires_after_a_window_without_growth_on_a_saturating_curve() {
        // Synthetic growth: new fields every trial for 30 trials, one every third trial until
        // 45, then none. With W = 10 the plateau is the tenth silent trial after 43 (the last
        // growth), trial 53 (0-based).
        let mut p = Plateau::new(10, 1);
        let mut fired = Vec::new();
        for t in 0..80 {
            let new = if t < 30 {
                2
            } else if t < 45 && t % 3 == 1 {
                1
            } else {
                0
            };
            if p.update(new) {
                fired.push(t);
            }
        }
        assert_eq!(fired[0], 53);
        // It restarts: the next firing is a full window later.
        assert_eq!(fired[1], 63);
    }
}
