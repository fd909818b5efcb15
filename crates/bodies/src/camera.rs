//! Pinhole cameras for visual servoing (docs/model/som.md §5.5): focal length in pixels, image size, pixel
//! noise and quantisation; a stereo rig of two cameras with vergence gives the 4-D "retinal"
//! vector `(u1, v1, u2, v2)` of the visuomotor papers.

use somalab_core::Rng;

use nalgebra::{Matrix3, Vector3};

use crate::backend::V3;
use crate::kinematics::axis_rotation;

/// One pinhole camera looking along its optical axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Optical centre, world frame, m.
    pub centre: V3,
    /// World → camera rotation (rows: camera x (image right), y (image down), z (optical axis)).
    pub rotation: Matrix3<f64>,
    /// Focal length, pixels.
    pub focal: f64,
    /// Image size `(width, height)`, pixels.
    pub size: (f64, f64),
    /// Gaussian pixel noise σ.
    pub noise: f64,
}

impl Camera {
    /// A camera at `centre` looking at `target`, with world +Z pointing up in the image.
    pub fn looking_at(centre: V3, target: V3, focal: f64, noise: f64) -> Self {
        let z = (Vector3::from(target) - Vector3::from(centre)).normalize();
        // Image x = z × up, image y = z × x (pointing down).
        let x = z.cross(&Vector3::z()).normalize();
        let y = z.cross(&x);
        Self {
            centre,
            rotation: Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()]),
            focal,
            size: (640.0, 480.0),
            noise,
        }
    }

    /// Noise-free image coordinates `(u, v)` in pixels (principal point at the image centre),
    /// or `None` behind the camera.
    pub fn project_exact(&self, p: V3) -> Option<(f64, f64)> {
        let c = self.rotation * (Vector3::from(p) - Vector3::from(self.centre));
        (c[2] > 1e-6).then(|| {
            (
                self.focal * c[0] / c[2] + self.size.0 / 2.0,
                self.focal * c[1] / c[2] + self.size.1 / 2.0,
            )
        })
    }

    /// Image coordinates with Gaussian noise, quantised to whole pixels.
    pub fn project(&self, p: V3, rng: &mut Rng) -> Option<(f64, f64)> {
        let (u, v) = self.project_exact(p)?;
        Some((
            (u + self.noise * rng.normal()).round(),
            (v + self.noise * rng.normal()).round(),
        ))
    }
}

/// Two cameras `distance` from `target`, symmetric about the x–z plane with vergence `angle`
/// (rad) between each optical axis and the x axis, looking at `target` from +x.
pub fn stereo_rig(target: V3, distance: f64, angle: f64, focal: f64, noise: f64) -> [Camera; 2] {
    let place = |s: f64| {
        let r = axis_rotation([0.0, 0.0, 1.0], s * angle);
        let off = r * Vector3::new(distance, 0.0, 0.0);
        Camera::looking_at(
            [target[0] + off[0], target[1] + off[1], target[2] + off[2]],
            target,
            focal,
            noise,
        )
    };
    [place(1.0), place(-1.0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinhole_projection() {
        let cam = Camera::looking_at([2.0, 0.0, 0.0], [0.0, 0.0, 0.0], 800.0, 0.0);
        // The target is at the principal point; a point 0.1 m up appears 40 px above it.
        assert_eq!(cam.project_exact([0.0, 0.0, 0.0]), Some((320.0, 240.0)));
        let (u, v) = cam.project_exact([0.0, 0.0, 0.1]).unwrap();
        assert!(
            (u - 320.0).abs() < 1e-9 && (v - (240.0 - 40.0)).abs() < 1e-9,
            "{u} {v}"
        );
        // A point towards the camera's left (+y seen from +x looking at −x) appears to the right.
        let (u, _) = cam.project_exact([0.0, 0.1, 0.0]).unwrap();
        assert!((u - 360.0).abs() < 1e-9, "{u}");
        assert_eq!(cam.project_exact([3.0, 0.0, 0.0]), None);
    }

    #[test]
    fn stereo_rig_sees_the_target_centred() {
        let rig = stereo_rig([0.5, 0.0, 0.3], 1.5, 0.2, 800.0, 0.0);
        for cam in &rig {
            let (u, v) = cam.project_exact([0.5, 0.0, 0.3]).unwrap();
            assert!((u - 320.0).abs() < 1e-9 && (v - 240.0).abs() < 1e-9);
        }
        assert!(rig[0].centre[1] > 0.0 && rig[1].centre[1] < 0.0);
    }
}
