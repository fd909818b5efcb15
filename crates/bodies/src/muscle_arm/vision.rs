//! A camera in front of the arm watching a green marker on the tip (docs/model/muscle-arm.md §4.6; Der &
//! Martius 2017 §3.8). Three sensors: the marker's image x and y from its centroid and a
//! size-based z, each scaled to [−1, 1]; 30 frames/s held to the control tick, one tick of
//! latency, 0.5 px centroid noise and 2 % area noise. The camera can roll about its optical
//! axis, the marker can be covered (the sensors freeze), and a dummy marker can replay a path
//! in place of the tip's: the learned one, reversed, or turned by 90° in the image.

use somalab_core::Rng;

use crate::backend::V3;
use crate::camera::Camera;

/// Marker radius, m.
const MARKER_RADIUS: f64 = 0.025;
/// Frame rate, Hz.
const FRAME_HZ: f64 = 30.0;
/// Depth range mapped to z ∈ [−1, 1], m.
const DEPTH_RANGE: (f64, f64) = (0.7, 1.2);

/// Where the vision sensors come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dummy {
    /// The real marker on the tip.
    None,
    /// A dummy replaying the marker's last recorded path, looped.
    Learned,
    /// The same path played backwards.
    Reversed,
    /// The same path turned by 90° about its mean in the image (a path the arm never made).
    Unrelated,
}

impl Dummy {
    /// The mode named `s`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "none" => Some(Dummy::None),
            "learned" => Some(Dummy::Learned),
            "reversed" => Some(Dummy::Reversed),
            "unrelated" => Some(Dummy::Unrelated),
            _ => None,
        }
    }
}

/// Names of the dummy modes.
pub const DUMMIES: &[&str] = &["none", "learned", "reversed", "unrelated"];

/// The camera and its marker tracker.
#[derive(Debug, Clone)]
pub struct Vision {
    camera: Camera,
    /// Roll about the optical axis now and where it is turning to, rad; rate in rad/s.
    pub roll: f64,
    /// Target roll, rad.
    pub roll_target: f64,
    /// Roll rate, rad/s.
    pub roll_rate: f64,
    /// Marker covered: the sensors hold their last values.
    pub covered: bool,
    dummy: Dummy,
    /// Noise-free readings of the real marker, one per tick, the last `memory` ticks.
    memory: std::collections::VecDeque<[f64; 3]>,
    memory_len: usize,
    replay: Vec<[f64; 3]>,
    replay_k: usize,
    /// Sensor output now, and the frame that arrives at the next tick.
    held: [f64; 3],
    pending: [f64; 3],
    /// Noise-free reading of the real marker, and of what the sensors were fed this tick.
    pub truth: [f64; 3],
    /// What the dummy shows now (the sensors' source while a dummy plays).
    dummy_reading: [f64; 3],
    next_frame: f64,
    rng: Rng,
    /// Centroid noise σ, px.
    pub noise_px: f64,
    /// Relative area noise σ.
    pub noise_area: f64,
}

impl Vision {
    /// The camera's viewing pyramid, `depth` m deep, rolled by `roll` rad about its optical
    /// axis: the optical centre, then the four image corners (top-left, top-right,
    /// bottom-right, bottom-left), in the world frame (what a viewer draws as its frustum).
    pub fn frustum(&self, roll: f64, depth: f64) -> [[f64; 3]; 5] {
        let c = &self.camera;
        let (w, h) = (0.5 * c.size.0 / c.focal, 0.5 * c.size.1 / c.focal);
        let (cr, sr) = (roll.cos(), roll.sin());
        let world = |x: f64, y: f64| {
            let (xr, yr) = (cr * x - sr * y, sr * x + cr * y);
            [0, 1, 2].map(|k| {
                c.centre[k]
                    + depth
                        * (xr * c.rotation[(0, k)] + yr * c.rotation[(1, k)] + c.rotation[(2, k)])
            })
        };
        [
            c.centre,
            world(-w, -h),
            world(w, -h),
            world(w, h),
            world(-w, h),
        ]
    }

    /// A camera at (1.2, 0, −0.25) m looking along −x (§4.6), remembering `memory_ticks`
    /// ticks of the marker's path for the dummy.
    pub fn new(memory_ticks: usize, roll_rate: f64, seed: u64) -> Self {
        let centre = [1.2, 0.0, -0.25];
        let camera = Camera::looking_at(centre, [0.0, 0.0, -0.25], 500.0, 0.0);
        Self {
            camera,
            roll: 0.0,
            roll_target: 0.0,
            roll_rate,
            covered: false,
            dummy: Dummy::None,
            memory: std::collections::VecDeque::with_capacity(memory_ticks + 1),
            memory_len: memory_ticks.max(2),
            replay: Vec::new(),
            replay_k: 0,
            held: [0.0; 3],
            pending: [0.0; 3],
            truth: [0.0; 3],
            dummy_reading: [0.0; 3],
            next_frame: 0.0,
            rng: Rng::derive(seed, 201),
            noise_px: 0.5,
            noise_area: 0.02,
        }
    }

    /// The sensors `(x, y, z)` for a marker at `p` with pixel noise `(du, dv)` and relative
    /// area noise `da`, at the current roll.
    fn reading(&self, p: V3, du: f64, dv: f64, da: f64) -> [f64; 3] {
        let Some((u, v)) = self.camera.project_exact(p) else {
            return [0.0; 3];
        };
        let depth = {
            let r = self.camera.rotation.row(2);
            let d = [
                p[0] - self.camera.centre[0],
                p[1] - self.camera.centre[1],
                p[2] - self.camera.centre[2],
            ];
            r[0] * d[0] + r[1] * d[1] + r[2] * d[2]
        };
        let (x, y) = (u + du - 320.0, v + dv - 240.0);
        let (c, s) = (self.roll.cos(), self.roll.sin());
        let (xr, yr) = (c * x - s * y, s * x + c * y);
        // Apparent radius from the area π r², whose noise is relative.
        let f = self.camera.focal;
        let r = f * MARKER_RADIUS / depth * (1.0 + da).max(0.0).sqrt();
        let (r_min, r_max) = (
            f * MARKER_RADIUS / DEPTH_RANGE.1,
            f * MARKER_RADIUS / DEPTH_RANGE.0,
        );
        [
            (xr / 320.0).clamp(-1.0, 1.0),
            (yr / 240.0).clamp(-1.0, 1.0),
            (2.0 * (r - r_min) / (r_max - r_min) - 1.0).clamp(-1.0, 1.0),
        ]
    }

    /// One control tick of `dt` seconds ending at time `t`, the marker at `p`.
    pub fn tick(&mut self, t: f64, dt: f64, p: V3) {
        let step = self.roll_rate * dt;
        let d = self.roll_target - self.roll;
        self.roll += d.clamp(-step, step);
        self.truth = self.reading(p, 0.0, 0.0, 0.0);
        if self.dummy == Dummy::None {
            if self.memory.len() == self.memory_len {
                self.memory.pop_front();
            }
            self.memory.push_back(self.truth);
        }
        if self.dummy != Dummy::None && !self.replay.is_empty() {
            self.dummy_reading = self.replay[self.replay_k % self.replay.len()];
            self.replay_k += 1;
        }
        // The frame captured at the last tick arrives now; a new one is taken when due.
        self.held = self.pending;
        if t + 1e-9 >= self.next_frame {
            self.next_frame += 1.0 / FRAME_HZ;
            if self.covered {
                // Covered, the tracker sees nothing: the sensors keep their last values.
            } else if self.dummy != Dummy::None && !self.replay.is_empty() {
                self.pending = self.dummy_reading;
            } else {
                let (du, dv, da) = (
                    self.noise_px * self.rng.normal(),
                    self.noise_px * self.rng.normal(),
                    self.noise_area * self.rng.normal(),
                );
                self.pending = self.reading(p, du, dv, da);
            }
        }
    }

    /// The three vision sensors.
    pub fn sensors(&self) -> [f64; 3] {
        self.held
    }

    /// Switches the dummy: a dummy builds its loop from the marker's remembered path.
    pub fn set_dummy(&mut self, mode: Dummy) {
        self.dummy = mode;
        self.replay_k = 0;
        self.replay.clear();
        if mode == Dummy::None {
            return;
        }
        let path: Vec<[f64; 3]> = self.memory.iter().copied().collect();
        let lp = seamless_loop(&path);
        self.replay = match mode {
            Dummy::Learned | Dummy::None => lp,
            Dummy::Reversed => lp.into_iter().rev().collect(),
            Dummy::Unrelated => {
                let n = lp.len().max(1) as f64;
                let mx = lp.iter().map(|p| p[0]).sum::<f64>() / n;
                let my = lp.iter().map(|p| p[1]).sum::<f64>() / n;
                lp.into_iter()
                    .map(|p| [mx - (p[1] - my), my + (p[0] - mx), p[2]])
                    .collect()
            }
        };
    }

    /// The dummy mode now.
    pub fn dummy(&self) -> Dummy {
        self.dummy
    }

    /// Noise-free reading of the marker the tracker follows: the tip's, or the dummy's once
    /// one plays.
    pub fn marker(&self) -> [f64; 3] {
        if self.dummy != Dummy::None && !self.replay.is_empty() {
            self.dummy_reading
        } else {
            self.truth
        }
    }
}

/// The longest tail `path[s..]` (s within its first third) whose first sample best matches the
/// last, so that looping it has no jump.
fn seamless_loop(path: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let n = path.len();
    if n < 3 {
        return path.to_vec();
    }
    let last = path[n - 1];
    let dist = |p: &[f64; 3]| (0..3).map(|k| (p[k] - last[k]).powi(2)).sum::<f64>();
    // Compare one step on: path[s] should be where the tail goes after its last sample.
    let s = (1..n / 3)
        .min_by(|&a, &b| dist(&path[a - 1]).total_cmp(&dist(&path[b - 1])))
        .unwrap_or(1);
    path[s..].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frustum_projects_onto_the_image_corners_and_turns_with_the_roll() {
        let v = Vision::new(100, 0.5, 1);
        let [eye, tl, tr, br, bl] = v.frustum(0.0, 0.1);
        assert_eq!(eye, v.camera.centre);
        // Each corner lies on the ray through its image corner (640 × 480 px).
        let corners = [
            (tl, 0.0, 0.0),
            (tr, 640.0, 0.0),
            (br, 640.0, 480.0),
            (bl, 0.0, 480.0),
        ];
        for (p, u, w) in corners {
            let (pu, pw) = v.camera.project_exact(p).unwrap();
            assert!((pu - u).abs() < 1e-9 && (pw - w).abs() < 1e-9, "{pu} {pw}");
        }
        // A half turn swaps opposite corners.
        let turned = v.frustum(std::f64::consts::PI, 0.1);
        for k in 0..3 {
            assert!((turned[1][k] - br[k]).abs() < 1e-12 && (turned[2][k] - bl[k]).abs() < 1e-12);
        }
    }

    #[test]
    fn the_tip_at_rest_is_seen_near_the_image_centre_and_mid_depth() {
        let mut v = Vision::new(100, 0.5, 1);
        v.noise_px = 0.0;
        v.noise_area = 0.0;
        for k in 0..5 {
            v.tick(k as f64 * 0.01, 0.01, [0.28, 0.0, -0.30]);
        }
        let s = v.sensors();
        // 5 cm below the optical axis at 0.92 m: v = 500·0.05/0.92 = 27 px below the centre.
        assert!(s[0].abs() < 1e-9, "{s:?}");
        assert!((s[1] - 500.0 * 0.05 / 0.92 / 240.0).abs() < 1e-6, "{s:?}");
        // r = 500·0.025/0.92 = 13.6 px between 10.4 (1.2 m) and 17.9 (0.7 m).
        let (r, lo, hi) = (12.5 / 0.92, 12.5 / 1.2, 12.5 / 0.7);
        assert!((s[2] - (2.0 * (r - lo) / (hi - lo) - 1.0)).abs() < 1e-6);
    }

    #[test]
    fn a_quarter_roll_swaps_the_image_axes() {
        let mut v = Vision::new(100, 100.0, 1);
        v.noise_px = 0.0;
        v.noise_area = 0.0;
        // A marker 0.1 m to the tip's left appears right of the centre; rolled 90°, below it.
        let p = [0.28, 0.1, -0.25];
        v.tick(0.0, 0.01, p);
        v.tick(0.01, 0.01, p);
        let before = v.sensors();
        v.roll_target = std::f64::consts::FRAC_PI_2;
        for k in 2..100 {
            v.tick(k as f64 * 0.01, 0.01, p);
        }
        let after = v.sensors();
        assert!(before[0] > 0.1 && before[1].abs() < 1e-9, "{before:?}");
        assert!(after[0].abs() < 1e-9, "{after:?}");
        assert!(
            (after[1] - before[0] * 320.0 / 240.0).abs() < 1e-9,
            "{after:?}"
        );
    }

    #[test]
    fn dummies_replay_the_path_forwards_backwards_and_turned() {
        let mut v = Vision::new(300, 0.5, 1);
        v.noise_px = 0.0;
        v.noise_area = 0.0;
        // The tip circles at 1 Hz for 3 s: 100 ticks per lap.
        let at = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / 100.0;
            [0.28, 0.05 * a.cos(), -0.3 + 0.05 * a.sin()]
        };
        for k in 0..300 {
            v.tick(k as f64 * 0.01, 0.01, at(k));
        }
        let truth: Vec<[f64; 3]> = (0..300).map(|k| v.reading(at(k), 0.0, 0.0, 0.0)).collect();
        v.set_dummy(Dummy::Learned);
        let mut seen = Vec::new();
        for k in 300..600 {
            v.tick(k as f64 * 0.01, 0.01, at(0));
            seen.push(v.dummy_reading);
        }
        // The loop continues the circle without a jump: each step moves as little as the
        // real path's steps do.
        let step =
            |a: &[f64; 3], b: &[f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let real = step(&truth[1], &truth[0]);
        for w in seen.windows(2) {
            assert!(
                step(&w[1], &w[0]) < 1.5 * real,
                "jump {}",
                step(&w[1], &w[0])
            );
        }
        v.set_dummy(Dummy::None);
        v.set_dummy(Dummy::Reversed);
        v.tick(6.0, 0.01, at(0));
        let r0 = v.dummy_reading;
        v.tick(6.01, 0.01, at(0));
        let r1 = v.dummy_reading;
        // Reversed, it runs the other way round: the cross product of successive steps flips.
        let dir = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
            (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        };
        let fwd = dir(seen[0], seen[1], seen[2]);
        v.tick(6.02, 0.01, at(0));
        let rev = dir(r0, r1, v.dummy_reading);
        assert!(fwd * rev < 0.0, "{fwd} {rev}");
    }
}
