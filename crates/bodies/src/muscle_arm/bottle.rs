//! A half-filled 1 L bottle rigidly fixed under the tip, its water replaced by the standard
//! equivalent mechanical model of sloshing (docs/model/muscle-arm.md §4.2): a fixed mass plus one
//! spring–mass per mode, tuned to the first slosh mode, with one-sided contact springs where
//! the wave hits the walls or the caps. Each slosh mass is a multibody link on a prismatic
//! joint (exact reduced coordinates); springs, stops and their reactions are applied here.

use crate::backend::V3;
use crate::backend::{JointSpec, LinkId, LinkSpec, Physics};

/// Bottle radius R, m.
pub const RADIUS: f64 = 0.04;
/// Bottle length, m.
pub const LENGTH: f64 = 0.25;
/// Water, kg (half full).
pub const WATER: f64 = 0.5;
/// Empty bottle, kg.
pub const SHELL: f64 = 0.05;
/// Contact stiffness of the walls and caps, N/m.
const CONTACT_K: f64 = 2e4;

/// How the water loses energy: in its waves and where it hits the walls and caps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SloshDamping {
    /// Modal damping ratio of the slosh springs (0.05 for a calm wave; breaking waves at
    /// large amplitude dissipate more).
    pub mode_zeta: f64,
    /// Damping ratio of a wall or cap contact; the restitution is e = exp(−ζπ/√(1−ζ²)),
    /// 0.456 gives e = 0.2, 1 an impact without rebound.
    pub contact_zeta: f64,
}
/// Mass of the carrier link that lets a mass slide in a plane (two prismatic joints in series).
const CARRIER_MASS: f64 = 1e-3;

/// How the bottle is fixed to the tip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mount {
    /// Axis along the forearm (world X at rest), 6 cm under the tip.
    Horizontal,
    /// Axis horizontal and across the forearm (world Y at rest), 6 cm under the tip.
    Across,
    /// Axis vertical, hanging from its neck at the tip.
    Vertical,
}

/// One translational slosh degree of freedom: a spring `k`, stops at `lo`/`hi` along the axis.
#[derive(Debug, Clone, Copy)]
pub struct SloshDof {
    /// The link whose joint is this DOF.
    pub link: LinkId,
    /// Link that carries the moving mass (the DOF's own link, or its child for a planar pair).
    pub mass_link: LinkId,
    /// Moving mass, kg.
    pub mass: f64,
    /// Spring rate m ω², N/m (0: a free mass).
    pub stiffness: f64,
    /// Viscous damping applied here, N·s/m (single sliders carry theirs as joint damping).
    pub damping: f64,
    /// Lower and upper stop along the axis, m.
    pub stops: [f64; 2],
    /// Sliding axis in the forearm frame.
    pub axis_f: V3,
}

/// A bottle with its slosh model.
#[derive(Debug, Clone)]
pub struct Bottle {
    /// The mount.
    pub mount: Mount,
    /// The slosh DOFs.
    pub dofs: Vec<SloshDof>,
    /// Bottle axis in the forearm frame (unit).
    pub axis_f: V3,
    /// Fixed share: (mass, centre in the forearm frame).
    pub fixed: (f64, V3),
    /// Every mass the bottle hangs on the forearm at rest: (kg, point in the forearm frame).
    pub loads: Vec<(f64, V3)>,
    /// Damping ratio of the wall and cap contacts.
    pub contact_zeta: f64,
    /// How many slosh channels the body reports (`slosh0` …): the DOFs built, also when the
    /// water is frozen and `dofs` is empty.
    pub channels: usize,
}

/// Natural pulsation of the first lateral mode of an upright cylinder, fill depth `h`:
/// ω² = (g ξ / R) tanh(ξ h / R), ξ = 1.8412 (docs/model/muscle-arm.md §4.2).
pub fn upright_lateral_omega(g: f64, h: f64) -> f64 {
    let xi = 1.8412;
    (g * xi / RADIUS * (xi * h / RADIUS).tanh()).sqrt()
}

/// Modal mass share of that mode: 2 tanh(ξh/R) / (ξ (ξ² − 1) h/R).
pub fn upright_lateral_share(h: f64) -> f64 {
    let xi: f64 = 1.8412;
    2.0 * (xi * h / RADIUS).tanh() / (xi * (xi * xi - 1.0) * h / RADIUS)
}

/// First axial mode of a shallow layer of depth `h` in a tank of length `l`:
/// ω² = (π g / l) tanh(π h / l).
pub fn shallow_axial_omega(g: f64, h: f64, l: f64) -> f64 {
    let pi = std::f64::consts::PI;
    (pi * g / l * (pi * h / l).tanh()).sqrt()
}

/// Modal mass share of that mode: (8/π³)(l/h) tanh(πh/l).
pub fn shallow_axial_share(h: f64, l: f64) -> f64 {
    let pi = std::f64::consts::PI;
    8.0 / pi.powi(3) * (l / h) * (pi * h / l).tanh()
}

/// A link on a prismatic joint from `parent` at `anchor` (parent frame).
fn slider(parent: LinkId, anchor: V3, axis: V3, mass: f64, damping: f64) -> LinkSpec {
    LinkSpec {
        parent,
        joint: JointSpec::Prismatic { axis },
        anchor_parent: anchor,
        anchor_child: [0.0; 3],
        mass,
        com: [0.0; 3],
        inertia: [1e-6; 3],
        damping,
        initial_angle: 0.0,
    }
}

impl Bottle {
    /// Builds the slosh links under the forearm link `fore`, whose frame sees the world axes
    /// `down`, `forward` (the forearm at rest) and `lateral`; `tip` is the tip in that frame
    /// and `first` the id the first new link gets. Returns the bottle and the links to append.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        mount: Mount,
        losses: SloshDamping,
        g: f64,
        fore: LinkId,
        first: LinkId,
        tip: V3,
        down: V3,
        forward: V3,
        lateral: V3,
    ) -> (Self, Vec<LinkSpec>) {
        let at = |d: f64| [0, 1, 2].map(|k| tip[k] + d * down[k]);
        let mut links = Vec::new();
        let mut dofs = Vec::new();
        let damping = |m: f64, k: f64| 2.0 * losses.mode_zeta * (k * m).sqrt();
        match mount {
            Mount::Horizontal | Mount::Across => {
                let (forward, lateral) = if mount == Mount::Across {
                    (lateral, forward)
                } else {
                    (forward, lateral)
                };
                let centre = at(RADIUS + 0.02);
                // A shallow layer of mean depth πR/4 over the bottle's length.
                let h = std::f64::consts::PI * RADIUS / 4.0;
                let w_ax = shallow_axial_omega(g, h, LENGTH);
                let m_ax = WATER * shallow_axial_share(h, LENGTH).min(1.0);
                let k_ax = m_ax * w_ax * w_ax;
                // Across the half-full circle: ω² R / g ≈ 1.17 (2.7 Hz), 0.05 kg.
                let m_tr = 0.05;
                let k_tr = m_tr * 1.17 * g / RADIUS;
                links.push(slider(fore, centre, forward, m_ax, damping(m_ax, k_ax)));
                dofs.push(SloshDof {
                    link: first,
                    mass_link: first,
                    mass: m_ax,
                    stiffness: k_ax,
                    damping: 0.0,
                    stops: [-0.08, 0.08],
                    axis_f: forward,
                });
                links.push(slider(fore, centre, lateral, m_tr, damping(m_tr, k_tr)));
                dofs.push(SloshDof {
                    link: first + 1,
                    mass_link: first + 1,
                    mass: m_tr,
                    stiffness: k_tr,
                    damping: 0.0,
                    stops: [-RADIUS, RADIUS],
                    axis_f: lateral,
                });
                let fixed = WATER + SHELL - m_ax - m_tr;
                let channels = dofs.len();
                (
                    Bottle {
                        mount,
                        dofs,
                        axis_f: forward,
                        fixed: (fixed, centre),
                        loads: vec![(fixed, centre), (m_ax, centre), (m_tr, centre)],
                        contact_zeta: losses.contact_zeta,
                        channels,
                    },
                    links,
                )
            }
            Mount::Vertical => {
                let h = WATER / (1000.0 * std::f64::consts::PI * RADIUS * RADIUS);
                let w = upright_lateral_omega(g, h);
                let m_lat = WATER * upright_lateral_share(h);
                let k_lat = m_lat * w * w;
                // The free surface sits h above the bottom, the bottom LENGTH below the tip.
                let surface = at(LENGTH - h);
                links.push(slider(fore, surface, forward, CARRIER_MASS, 0.0));
                links.push(slider(first, [0.0; 3], lateral, m_lat, 0.0));
                for (k, axis) in [(0, forward), (1, lateral)] {
                    dofs.push(SloshDof {
                        link: first + k,
                        mass_link: first + 1,
                        mass: m_lat,
                        stiffness: k_lat,
                        damping: damping(m_lat, k_lat),
                        stops: [-RADIUS, RADIUS],
                        axis_f: axis,
                    });
                }
                // The rest of the water, free along the axis: it rests on the bottom and
                // hits the top after a 0.15 m air gap (the paper's vertical shaking).
                let m_free = WATER - m_lat;
                let centre_of_rest = at(LENGTH - 0.5 * h);
                let up = down.map(|x| -x);
                links.push(slider(fore, centre_of_rest, up, m_free, 0.0));
                dofs.push(SloshDof {
                    link: first + 2,
                    mass_link: first + 2,
                    mass: m_free,
                    stiffness: 0.0,
                    damping: 0.0,
                    stops: [0.0, LENGTH - h],
                    axis_f: up,
                });
                let channels = dofs.len();
                (
                    Bottle {
                        mount,
                        dofs,
                        axis_f: up,
                        fixed: (SHELL, at(0.5 * LENGTH)),
                        loads: vec![
                            (SHELL, at(0.5 * LENGTH)),
                            (m_lat, surface),
                            (m_free, centre_of_rest),
                        ],
                        contact_zeta: losses.contact_zeta,
                        channels,
                    },
                    links,
                )
            }
        }
    }

    /// Adds the springs, the modal damping of the planar pair and the contact forces of the
    /// stops, with their reactions on the forearm `fore`, for the next physics step.
    pub fn apply(&self, physics: &mut dyn Physics, fore: LinkId) {
        for d in &self.dofs {
            let (s, sd) = physics.joint_state(d.link);
            let mut f = -d.stiffness * s - d.damping * sd;
            let c = 2.0 * self.contact_zeta * (CONTACT_K * d.mass).sqrt();
            if s > d.stops[1] {
                f += (-CONTACT_K * (s - d.stops[1]) - c * sd).min(0.0);
            } else if s < d.stops[0] {
                f += (CONTACT_K * (d.stops[0] - s) - c * sd).max(0.0);
            }
            if f == 0.0 {
                continue;
            }
            let at = physics.point_world(d.mass_link, [0.0; 3]);
            let origin = physics.point_world(fore, [0.0; 3]);
            let tip_of_axis = physics.point_world(fore, d.axis_f);
            let axis = [0, 1, 2].map(|k| tip_of_axis[k] - origin[k]);
            let force = axis.map(|a| a * f);
            physics.add_force(d.mass_link, at, force);
            physics.add_force(fore, at, force.map(|x| -x));
        }
    }

    /// Displacement of every slosh DOF, m (no allocation: read every tick).
    pub fn displacements<'a>(&'a self, physics: &'a dyn Physics) -> impl Iterator<Item = f64> + 'a {
        self.dofs.iter().map(|d| physics.joint_state(d.link).0)
    }

    /// Bottle axis in world coordinates.
    pub fn axis_world(&self, physics: &dyn Physics, fore: LinkId) -> V3 {
        let o = physics.point_world(fore, [0.0; 3]);
        let a = physics.point_world(fore, self.axis_f);
        [a[0] - o[0], a[1] - o[1], a[2] - o[2]]
    }
}
