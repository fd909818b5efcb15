//! The developmental agent (docs/model/developmental.md §3–§4): per trial it selects an action (directed
//! to the most excited field, the "full on" reflex, or a spontaneous burst), observes where the
//! action ended, updates its three field maps, and lifts constraints when its driving map's
//! growth plateaus (contact sensing first; then, in the coarse-to-fine set-up, finer maps).

use std::f64::consts::FRAC_PI_4;

use somalab_core::{Error, Rng};

use super::encoding::{ArmGeometry, Calibration, Encoding};
use super::field_map::{Field, FieldKind, FieldMap};
use super::plateau::Plateau;

/// What a directed action aims at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replay {
    /// The linked motor field's centre (field size trades speed for accuracy).
    FieldCentre,
    /// The exact extent stored with the field.
    StoredValue,
}

/// The agent's constants (docs/model/developmental.md §3.1 defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentConfig {
    /// Arm geometry, for the encodings.
    pub geometry: ArmGeometry,
    /// The proprioceptive encoding of the sensory maps.
    pub encoding: Encoding,
    /// Sheet side L.
    pub sheet: f64,
    /// Field diameters of the three maps, fine to coarse.
    pub diameters: [f64; 3],
    /// Spacing as a fraction of the diameter.
    pub spacing_ratio: f64,
    /// Index of the driving map at the start (1: medium).
    pub driving: usize,
    /// Habituation η of an attended or revisited field.
    pub eta: f64,
    /// Habituation of the other fields in the support set.
    pub eta_neighbour: f64,
    /// Novelty decay λ_ν per trial.
    pub novelty_decay: f64,
    /// Habituation recovery ρ per trial.
    pub recovery: f64,
    /// Salience σ of a touch.
    pub sigma_touch: f64,
    /// Salience decay γ_σ per familiar touch.
    pub sigma_decay: f64,
    /// Attention threshold θ_act.
    pub attention_threshold: f64,
    /// Initial reflex drive R₀.
    pub reflex_drive: f64,
    /// Reflex fading η_R.
    pub reflex_fade: f64,
    /// Reflex threshold θ_R.
    pub reflex_threshold: f64,
    /// What directed actions aim at.
    pub replay: Replay,
    /// Contact sensing at the start (off in the paper's first trials).
    pub contact_at_start: bool,
    /// Window of the plateau that lifts contact sensing (0: never lifted by the agent).
    pub contact_window: usize,
    /// Coarse-to-fine: drive from the coarsest map and switch finer on each plateau.
    pub coarse_to_fine: bool,
    /// Window of the plateau that switches scale.
    pub scale_window: usize,
    /// Motor extent of a full joint range (k·90°; 2 with k = 1/(45°/s)).
    pub motor_range: f64,
    /// Seed of the spontaneous directions.
    pub seed: u64,
}

impl Default for AgentConfig {
    fn default() -> Self {
        Self {
            geometry: ArmGeometry::default(),
            encoding: Encoding::Joint,
            sheet: 320.0,
            diameters: [10.0, 20.0, 40.0],
            spacing_ratio: 0.5,
            driving: 1,
            eta: 0.5,
            eta_neighbour: 0.25,
            novelty_decay: 0.35,
            recovery: 0.9,
            sigma_touch: 0.6,
            sigma_decay: 0.85,
            attention_threshold: 0.4,
            reflex_drive: 1.0,
            reflex_fade: 0.25,
            reflex_threshold: 0.3,
            replay: Replay::FieldCentre,
            contact_at_start: false,
            contact_window: 10,
            coarse_to_fine: false,
            scale_window: 5,
            motor_range: 2.0,
            seed: 1,
        }
    }
}

/// How an action was chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// The "full on" reflex, M = (1, 1).
    Reflex,
    /// Replay of the motor link of a sensory field on the driving map.
    Directed {
        /// The attended field.
        site: (u32, u32),
        /// Its kind.
        kind: FieldKind,
        /// The motor extent aimed at.
        target: [f64; 2],
    },
    /// An energetic burst in direction α.
    Spontaneous {
        /// Direction in motor space, rad.
        alpha: f64,
    },
}

impl Action {
    /// The drive vector M (max-norm 1).
    pub fn drive(&self) -> [f64; 2] {
        match *self {
            Action::Reflex => [1.0, 1.0],
            Action::Directed { target, .. } => {
                let n = target[0].abs().max(target[1].abs());
                if n < 1e-12 {
                    [0.0, 0.0]
                } else {
                    [target[0] / n, target[1] / n]
                }
            }
            Action::Spontaneous { alpha } => {
                let (c, s) = (alpha.cos(), alpha.sin());
                let n = c.max(s);
                [c / n, s / n]
            }
        }
    }

    /// The extent at which the action stops of itself (directed replays only).
    pub fn target(&self) -> Option<[f64; 2]> {
        match *self {
            Action::Directed { target, .. } => Some(target),
            _ => None,
        }
    }

    /// 0 reflex, 1 directed, 2 spontaneous.
    pub fn code(&self) -> u8 {
        match self {
            Action::Reflex => 0,
            Action::Directed { .. } => 1,
            Action::Spontaneous { .. } => 2,
        }
    }
}

/// Why an outward action stopped (docs/model/developmental.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// A driven joint reached its stop.
    Limit,
    /// The fingertip sensed an object (contact sensing on).
    Contact,
    /// A replay reached its stored extent.
    Target,
    /// 5 s passed.
    Timeout,
}

/// What the body reports at the end of an outward action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Joint angles at the end.
    pub q: [f64; 2],
    /// Whether the fingertip senses an object.
    pub touch: bool,
    /// Why it stopped.
    pub stop: StopReason,
    /// Motor extents d = ∫M dt since leaving rest.
    pub extent: [f64; 2],
}

/// What one trial did to the maps.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRecord {
    /// Trial number, from 1.
    pub trial: u32,
    /// The action.
    pub action: Action,
    /// Sheet coordinates of the end state.
    pub point: [f64; 2],
    /// Winner site on the driving map.
    pub winner: (u32, u32),
    /// Fields created this trial, per map (fine to coarse).
    pub created: [bool; 3],
    /// Kind of the field created on the driving map, if any.
    pub created_kind: Option<FieldKind>,
    /// A changed stimulus (touch appeared or vanished) on the driving map.
    pub changed: bool,
    /// Global excitation G on the driving map after the trial.
    pub global_excitation: f64,
    /// Boundary + body fields per map.
    pub boundary: [usize; 3],
    /// Internal fields per map.
    pub internal: [usize; 3],
    /// Contact sensing after this trial's constraint update.
    pub contact_enabled: bool,
    /// The driving map (index) during this trial.
    pub driving: usize,
    /// Contact sensing was lifted at the end of this trial.
    pub contact_lifted: bool,
    /// The driving map switched finer at the end of this trial.
    pub scale_switched: bool,
}

/// The agent.
pub struct DevAgent {
    /// Configuration.
    pub cfg: AgentConfig,
    /// The maps, fine to coarse.
    pub maps: Vec<FieldMap>,
    /// Encoding calibration.
    pub calibration: Calibration,
    /// Index of the driving map.
    pub driving: usize,
    /// Reflex drive R.
    pub reflex: f64,
    /// Whether the touch sensor is attended to.
    pub contact_enabled: bool,
    trial: u32,
    pending: Option<Action>,
    rng: Rng,
    contact_plateau: Plateau,
    scale_plateau: Plateau,
}

impl DevAgent {
    /// A newborn agent with empty maps.
    pub fn new(cfg: AgentConfig) -> Result<Self, Error> {
        for (k, v) in [
            ("eta", cfg.eta),
            ("eta_neighbour", cfg.eta_neighbour),
            ("novelty_decay", cfg.novelty_decay),
            ("recovery", cfg.recovery),
            ("sigma_decay", cfg.sigma_decay),
            ("reflex_fade", cfg.reflex_fade),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::BadValue {
                    key: format!("task.{k}"),
                    value: v.to_string(),
                    expected: "a fraction in [0, 1]".into(),
                });
            }
        }
        if !(cfg.spacing_ratio > 0.0 && cfg.spacing_ratio <= 1.0) {
            return Err(Error::BadValue {
                key: "task.spacing_ratio".into(),
                value: cfg.spacing_ratio.to_string(),
                expected: "a spacing of (0, 1] field diameters (1: fields only touch)".into(),
            });
        }
        let maps = cfg
            .diameters
            .iter()
            .map(|&d| FieldMap::new(d, d * cfg.spacing_ratio, cfg.sheet, cfg.motor_range))
            .collect::<Result<Vec<_>, _>>()?;
        let calibration = Calibration::new(cfg.encoding, &cfg.geometry, cfg.sheet);
        let driving = if cfg.coarse_to_fine {
            2
        } else {
            cfg.driving.min(2)
        };
        Ok(Self {
            maps,
            calibration,
            driving,
            reflex: cfg.reflex_drive,
            contact_enabled: cfg.contact_at_start,
            trial: 0,
            pending: None,
            rng: Rng::derive(cfg.seed, 301),
            contact_plateau: Plateau::new(cfg.contact_window.max(1), 1),
            scale_plateau: Plateau::new(cfg.scale_window.max(1), 1),
            cfg,
        })
    }

    /// The joint configuration's point on the sheet.
    pub fn point(&self, q: [f64; 2]) -> [f64; 2] {
        self.calibration.point(&self.cfg.geometry, q)
    }

    /// Lattice sites of map `map` that win for at least one point of the far edges of the
    /// joint box (q₁ = limit or q₂ = limit, 4000 samples each): the boundary fields the map can
    /// have (docs/model/developmental.md §2.1).
    pub fn possible_boundary(&self, map: usize) -> usize {
        let m = &self.maps[map.min(2)];
        let lim = self.cfg.geometry.limit;
        let mut sites = std::collections::BTreeSet::new();
        for k in 0..4000 {
            let v = lim * k as f64 / 3999.0;
            for q in [[lim, v], [v, lim]] {
                sites.insert(m.winner(self.point(q)));
            }
        }
        sites.len()
    }

    /// Trials so far.
    pub fn trials(&self) -> u32 {
        self.trial
    }

    /// Step 2 of §3.1: choose the next action.
    pub fn select(&mut self) -> Action {
        self.trial += 1;
        let map = &self.maps[self.driving];
        let best = map.sensory.iter().map(|(s, f)| (*s, f)).fold(
            None::<((u32, u32), &Field)>,
            |b, (s, f)| match b {
                Some((_, g)) if g.excitation() >= f.excitation() => b,
                _ => Some((s, f)),
            },
        );
        let action = match best {
            Some((site, f)) if f.excitation() >= self.cfg.attention_threshold => {
                let target = match self.cfg.replay {
                    Replay::FieldCentre => map.motor_centre_extent(f.motor_link),
                    Replay::StoredValue => f.extent,
                };
                Action::Directed {
                    site,
                    kind: f.kind,
                    target,
                }
            }
            _ if self.reflex >= self.cfg.reflex_threshold => {
                self.reflex *= 1.0 - self.cfg.reflex_fade;
                Action::Reflex
            }
            _ => Action::Spontaneous {
                alpha: self.rng.uniform() * 2.0 * FRAC_PI_4,
            },
        };
        self.pending = Some(action);
        action
    }

    /// Steps 4–9 of §3.1: habituate the attended field, map the end state on every scale,
    /// decay, and update the constraints.
    pub fn observe(&mut self, o: &Outcome) -> TrialRecord {
        let action = self
            .pending
            .take()
            .unwrap_or(Action::Spontaneous { alpha: 0.0 });
        let cfg = self.cfg.clone();
        let attended = match action {
            Action::Directed { site, .. } => Some(site),
            _ => None,
        };
        if let Some(site) = attended {
            if let Some(f) = self.maps[self.driving].sensory.get_mut(&site) {
                f.h *= 1.0 - cfg.eta;
                f.sigma *= cfg.sigma_decay;
            }
        }
        let touch = o.touch && self.contact_enabled;
        let p = self.point(o.q);
        let mut created = [false; 3];
        let mut created_kind = None;
        let mut changed_on_driving = false;
        let kind_new = if touch {
            FieldKind::Internal
        } else if action == Action::Reflex {
            FieldKind::Body
        } else {
            FieldKind::Boundary
        };
        for (mi, map) in self.maps.iter_mut().enumerate() {
            let w = map.winner(p);
            let fresh_sigma = if touch { cfg.sigma_touch } else { 0.0 };
            match map.sensory.get_mut(&w) {
                None => {
                    map.sensory.insert(
                        w,
                        Field {
                            born_trial: self.trial,
                            kind: kind_new,
                            s_mean: p,
                            touch,
                            visits: 1,
                            last_visit: self.trial,
                            motor_link: (0, 0),
                            extent: o.extent,
                            nu: 1.0,
                            sigma: fresh_sigma,
                            h: 1.0,
                        },
                    );
                    created[mi] = true;
                    if mi == self.driving {
                        created_kind = Some(kind_new);
                    }
                }
                Some(f) => {
                    f.visits += 1;
                    f.last_visit = self.trial;
                    let k = f.visits as f64;
                    for a in 0..2 {
                        f.s_mean[a] += (p[a] - f.s_mean[a]) / k;
                    }
                    f.extent = o.extent;
                    if f.touch != touch {
                        f.nu = 1.0;
                        f.sigma = fresh_sigma;
                        f.touch = touch;
                        if mi == self.driving {
                            changed_on_driving = true;
                        }
                    } else if !(mi == self.driving && attended == Some(w)) {
                        f.h *= 1.0 - cfg.eta;
                        f.sigma *= cfg.sigma_decay;
                    }
                }
            }
            map.link(w, o.extent);
            for s in map.support(p) {
                if s != w {
                    if let Some(f) = map.sensory.get_mut(&s) {
                        f.h *= 1.0 - cfg.eta_neighbour;
                    }
                }
            }
            for f in map.sensory.values_mut() {
                f.nu *= cfg.novelty_decay;
                f.h = 1.0 - (1.0 - f.h) * cfg.recovery;
            }
        }
        let driving = self.driving;
        let new_on_driving = usize::from(created[driving]);
        let mut contact_lifted = false;
        let mut scale_switched = false;
        if !self.contact_enabled
            && cfg.contact_window > 0
            && self.contact_plateau.update(new_on_driving)
        {
            self.contact_enabled = true;
            contact_lifted = true;
        }
        if cfg.coarse_to_fine && self.driving > 0 && self.scale_plateau.update(new_on_driving) {
            self.driving -= 1;
            scale_switched = true;
        }
        let count = |k: FieldKind| -> [usize; 3] { [0, 1, 2].map(|i| self.maps[i].count(k)) };
        let body = count(FieldKind::Body);
        let bnd = count(FieldKind::Boundary);
        TrialRecord {
            trial: self.trial,
            action,
            point: p,
            winner: self.maps[driving].winner(p),
            created,
            created_kind,
            changed: changed_on_driving,
            global_excitation: self.maps[driving].global_excitation(),
            boundary: [0, 1, 2].map(|i| bnd[i] + body[i]),
            internal: count(FieldKind::Internal),
            contact_enabled: self.contact_enabled,
            driving,
            contact_lifted,
            scale_switched,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(q: [f64; 2], touch: bool) -> Outcome {
        Outcome {
            q,
            touch,
            stop: if touch {
                StopReason::Contact
            } else {
                StopReason::Limit
            },
            extent: [q[0] / FRAC_PI_4, q[1] / FRAC_PI_4],
        }
    }

    #[test]
    fn the_newborn_reflexes_a_few_times_then_bursts() {
        let mut a = DevAgent::new(AgentConfig::default()).unwrap();
        let mut kinds = Vec::new();
        for _ in 0..12 {
            let act = a.select();
            kinds.push(act.code());
            // Every act ends at the far corner (a boundary, no touch).
            a.observe(&outcome([1.2, 1.5], false));
        }
        // R = 1, 0.75, 0.56, 0.42, 0.32 ≥ 0.3: five reflexes, then no more (the only field is
        // familiar, so nothing is excited enough to attend).
        assert_eq!(&kinds[..5], &[0, 0, 0, 0, 0]);
        assert!(kinds[5..].iter().all(|&k| k == 2), "{kinds:?}");
    }

    #[test]
    fn fields_are_created_once_then_habituate_and_decay() {
        let mut a = DevAgent::new(AgentConfig {
            contact_at_start: true,
            ..Default::default()
        })
        .unwrap();
        a.select();
        let r = a.observe(&outcome([0.7, 0.5], true));
        assert_eq!(r.created, [true, true, true]);
        assert_eq!(r.created_kind, Some(FieldKind::Internal));
        let f = a.maps[1].sensory[&r.winner].clone();
        // Created with ν = 1, σ = 0.6, h = 1, then decayed once: ν = 0.35.
        assert!((f.nu - 0.35).abs() < 1e-12 && (f.sigma - 0.6).abs() < 1e-12 && f.h == 1.0);
        // A touch field is excited enough to be attended next ("repeated touching"); the
        // repetition habituates it below the attention threshold.
        let act = a.select();
        assert!(matches!(act, Action::Directed { site, .. } if site == r.winner));
        a.observe(&outcome([0.7, 0.5], true));
        let after = a.maps[1].sensory[&r.winner].excitation();
        assert!(after < f.excitation() && after < 0.4, "{after}");
        // Acting elsewhere, habituation recovers until the field wins attention again.
        let mut back = None;
        for k in 0..20 {
            if let Action::Directed { site, .. } = a.select() {
                if site == r.winner {
                    back = Some(k);
                    break;
                }
            }
            a.observe(&outcome([1.5, 0.1 + 0.07 * k as f64], false));
        }
        assert!(back.is_some(), "attention never came back");
        // The same place without touch is a changed stimulus: novel again.
        let r2 = a.observe(&outcome([0.7, 0.5], false));
        assert!(r2.changed && !r2.created[1]);
    }

    #[test]
    fn the_possible_boundary_counts_match_the_calibration() {
        for (enc, want) in [
            (Encoding::Joint, [129, 65, 33]),
            (Encoding::Cartesian, [121, 62, 30]),
        ] {
            let a = DevAgent::new(AgentConfig {
                encoding: enc,
                ..Default::default()
            })
            .unwrap();
            let got = [0, 1, 2].map(|m| a.possible_boundary(m));
            assert_eq!(got, want, "{enc:?}");
        }
    }

    #[test]
    fn contact_is_lifted_after_ten_trials_without_growth() {
        let mut a = DevAgent::new(AgentConfig::default()).unwrap();
        let mut lifted = None;
        for t in 1..=40 {
            a.select();
            let r = a.observe(&outcome([1.0, 1.0], true));
            assert!(!r.created_kind.is_some_and(|k| k == FieldKind::Internal) || a.contact_enabled);
            if r.contact_lifted {
                lifted = Some(t);
                break;
            }
        }
        // One field on trial 1, then ten silent trials: lifted at the end of trial 11.
        assert_eq!(lifted, Some(11));
    }
}

impl somalab_core::Inspect for DevAgent {
    fn inspectables(&self) -> Vec<&'static str> {
        vec![
            "trial",
            "reflex_drive",
            "contact_enabled",
            "driving_diameter",
            "global_excitation",
            "max_excitation",
            "fields_small",
            "fields_medium",
            "fields_large",
            "internal_driving",
        ]
    }

    fn inspect(&self, name: &str) -> Option<somalab_core::Inspection<'_>> {
        use somalab_core::Inspection::Scalar;
        let d = &self.maps[self.driving];
        Some(Scalar(match name {
            "trial" => f64::from(self.trial),
            "reflex_drive" => self.reflex,
            "contact_enabled" => f64::from(u8::from(self.contact_enabled)),
            "driving_diameter" => d.diameter,
            "global_excitation" => d.global_excitation(),
            "max_excitation" => d
                .sensory
                .values()
                .map(Field::excitation)
                .fold(0.0, f64::max),
            "fields_small" => self.maps[0].sensory.len() as f64,
            "fields_medium" => self.maps[1].sensory.len() as f64,
            "fields_large" => self.maps[2].sensory.len() as f64,
            "internal_driving" => d.count(FieldKind::Internal) as f64,
            _ => return None,
        }))
    }
}

#[cfg(test)]
mod inspect_tests {
    use super::*;
    use somalab_core::{Inspect, Inspection};

    #[test]
    fn every_inspectable_answers() {
        let mut a = DevAgent::new(AgentConfig::default()).unwrap();
        a.select();
        a.observe(&Outcome {
            q: [1.0, 1.0],
            touch: false,
            stop: StopReason::Limit,
            extent: [1.27, 1.27],
        });
        for name in a.inspectables() {
            assert!(a.inspect(name).is_some(), "{name}");
        }
        assert_eq!(a.inspect("fields_medium"), Some(Inspection::Scalar(1.0)));
        assert_eq!(a.inspect("reflex_drive"), Some(Inspection::Scalar(0.75)));
        assert!(a.inspect("nothing").is_none());
    }
}
