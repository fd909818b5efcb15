//! The 3D view's orbit camera: a pinhole at `distance` from `target`, turned by `yaw` about the
//! world's Z (up) and raised by `pitch`; points project as (f x/z, f y/z) in the camera frame,
//! and a screen point unprojects onto the plane at a chosen depth (how a drag moves a part).

/// An orbit camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at, m.
    pub target: [f64; 3],
    /// Turn about Z, rad.
    pub yaw: f64,
    /// Elevation above the XY plane, rad.
    pub pitch: f64,
    /// Distance from the target, m.
    pub distance: f64,
    /// Vertical field of view, rad.
    pub fov: f64,
}

/// A camera frame: eye position and its right, up and forward axes.
#[derive(Debug, Clone, Copy)]
struct Frame {
    eye: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    forward: [f64; 3],
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt().max(1e-300);
    [a[0] / n, a[1] / n, a[2] / n]
}

impl OrbitCamera {
    /// A camera that frames the box `lo`–`hi` from the front-right, slightly above.
    pub fn framing(lo: [f64; 3], hi: [f64; 3]) -> Self {
        let target = [
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ];
        let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.1, f64::max);
        let fov = 45f64.to_radians();
        Self {
            target,
            yaw: -60f64.to_radians(),
            pitch: 20f64.to_radians(),
            distance: 0.8 * size / (0.5 * fov).tan(),
            fov,
        }
    }

    fn frame(&self) -> Frame {
        let (cp, sp) = (self.pitch.cos(), self.pitch.sin());
        let (cy, sy) = (self.yaw.cos(), self.yaw.sin());
        let back = [cp * cy, cp * sy, sp];
        let eye = [
            self.target[0] + self.distance * back[0],
            self.target[1] + self.distance * back[1],
            self.target[2] + self.distance * back[2],
        ];
        let forward = [-back[0], -back[1], -back[2]];
        let right = unit(cross(forward, [0.0, 0.0, 1.0]));
        let up = cross(right, forward);
        Frame {
            eye,
            right,
            up,
            forward,
        }
    }

    /// Focal length in pixels for a view `height` pixels tall.
    fn focal(&self, height: f64) -> f64 {
        0.5 * height / (0.5 * self.fov).tan()
    }

    /// Screen position (pixels from the view's top-left, in a `size` view) and depth (m along
    /// the view direction) of world point `p`; `None` behind the camera.
    pub fn project(&self, p: [f64; 3], size: [f64; 2]) -> Option<([f64; 2], f64)> {
        let fr = self.frame();
        let d = sub(p, fr.eye);
        let z = dot(d, fr.forward);
        if z <= 1e-6 {
            return None;
        }
        let f = self.focal(size[1]);
        let x = 0.5 * size[0] + f * dot(d, fr.right) / z;
        let y = 0.5 * size[1] - f * dot(d, fr.up) / z;
        Some(([x, y], z))
    }

    /// The world point at depth `z` under screen position `s`: the inverse of
    /// [`OrbitCamera::project`] on the plane facing the camera at that depth.
    pub fn unproject(&self, s: [f64; 2], z: f64, size: [f64; 2]) -> [f64; 3] {
        let fr = self.frame();
        let f = self.focal(size[1]);
        let a = (s[0] - 0.5 * size[0]) * z / f;
        let b = (0.5 * size[1] - s[1]) * z / f;
        [
            fr.eye[0] + fr.forward[0] * z + fr.right[0] * a + fr.up[0] * b,
            fr.eye[1] + fr.forward[1] * z + fr.right[1] * a + fr.up[1] * b,
            fr.eye[2] + fr.forward[2] * z + fr.right[2] * a + fr.up[2] * b,
        ]
    }

    /// Orbits by screen pixels `dx`, `dy` (0.01 rad per pixel; the pitch stays within ±89°).
    pub fn orbit(&mut self, dx: f64, dy: f64) {
        self.yaw -= 0.01 * dx;
        self.pitch = (self.pitch + 0.01 * dy).clamp(-89f64.to_radians(), 89f64.to_radians());
    }

    /// Moves the target with the screen by `dx`, `dy` pixels in a `size` view.
    pub fn pan(&mut self, dx: f64, dy: f64, size: [f64; 2]) {
        let fr = self.frame();
        let m = self.distance / self.focal(size[1]);
        for k in 0..3 {
            self.target[k] += m * (-dx * fr.right[k] + dy * fr.up[k]);
        }
    }

    /// Zooms by `factor` (> 1 moves closer).
    pub fn zoom(&mut self, factor: f64) {
        self.distance = (self.distance / factor.max(1e-3)).clamp(0.05, 100.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unproject_inverts_project_at_the_points_depth() {
        let mut cam = OrbitCamera::framing([-0.3, -0.2, -0.8], [0.4, 0.3, 0.1]);
        cam.orbit(37.0, -12.0);
        let size = [640.0, 480.0];
        let p = [0.12, -0.07, -0.41];
        let (s, z) = cam.project(p, size).unwrap();
        let q = cam.unproject(s, z, size);
        assert!((0..3).all(|k| (p[k] - q[k]).abs() < 1e-12), "{p:?} {q:?}");
        // The target sits at the centre of the view, `distance` away.
        let (c, zc) = cam.project(cam.target, size).unwrap();
        assert!((c[0] - 320.0).abs() < 1e-9 && (c[1] - 240.0).abs() < 1e-9);
        assert!((zc - cam.distance).abs() < 1e-12);
    }

    #[test]
    fn up_is_up_on_screen_and_points_behind_are_hidden() {
        let cam = OrbitCamera::framing([-0.1; 3], [0.1; 3]);
        let size = [400.0, 400.0];
        let (lo, _) = cam.project([0.0, 0.0, -0.1], size).unwrap();
        let (hi, _) = cam.project([0.0, 0.0, 0.1], size).unwrap();
        assert!(hi[1] < lo[1], "higher points are drawn higher");
        let fr = cam.frame();
        let behind = [
            fr.eye[0] - fr.forward[0],
            fr.eye[1] - fr.forward[1],
            fr.eye[2] - fr.forward[2],
        ];
        assert!(cam.project(behind, size).is_none());
    }
}
