//! The `Body` trait: anything with sensors and motors that time moves, simulated or real.

use crate::channel::Channel;
use crate::error::{Error, SimFailure};
use crate::inspect::Inspect;
use crate::param::{ParamSpec, Value};
use crate::scene::Scene;

/// A robot body. Controllers never see what is behind it (a physics engine or a real robot).
pub trait Body: Inspect + Send {
    /// Sensor channels, in the order [`Body::read_sensors`] writes them.
    fn sensors(&self) -> &[Channel];
    /// Motor channels, in the order [`Body::set_motors`] reads them. Commands lie in [−1, 1].
    fn motors(&self) -> &[Channel];
    /// Extra recorded state that is no sensor (object positions, tendon tensions …).
    fn probes(&self) -> &[Channel] {
        &[]
    }
    /// Writes the current sensor values.
    fn read_sensors(&self, out: &mut [f64]);
    /// Writes the current probe values, in [`Body::probes`] order.
    fn read_probes(&self, _out: &mut [f64]) {}
    /// Sets the motor commands, held until the next call.
    fn set_motors(&mut self, commands: &[f64]);
    /// The command a watchdog sends when the brain falls silent (docs/protocol.md §5): what
    /// keeps this body safe and still. Zero by default, the rest command of a body whose motors
    /// are centred on rest (the muscle arm's servos at their pretensioned length, zero torque).
    fn safe_command(&self, out: &mut [f64]) {
        out.fill(0.0);
    }
    /// Advances the body by `dt` seconds (physics substeps inside).
    fn step(&mut self, dt: f64) -> Result<(), SimFailure>;
    /// Simulated (or wall) time in seconds since the start.
    fn time(&self) -> f64;
    /// Applies an external force `force` (N, world frame) to the named part for `duration` s.
    fn push(&mut self, part: &str, _force: [f64; 3], _duration: f64) -> Result<(), Error> {
        Err(Error::Unsupported {
            what: format!("a push on `{part}`"),
            reason: "this body cannot be pushed".into(),
        })
    }
    /// Draws the body as it was when its probes read `probes` (a row in [`Body::probes`]
    /// order, live or recorded) into `out`, in world coordinates. Bodies that cannot draw
    /// themselves leave `out` empty.
    fn scene(&self, _probes: &[f64], _out: &mut Scene) {}
    /// The parameters [`Body::set_param`] accepts during a run, with their bounds, unit and
    /// help as the registry declares them; each spec's `default` holds the value now. A viewer
    /// builds its controls from this list.
    fn live_params(&self) -> Vec<ParamSpec> {
        Vec::new()
    }
    /// The parts [`Body::push`] accepts and where each is now (world frame, m): what a viewer
    /// lets a person grab.
    fn parts(&self) -> Vec<(String, [f64; 3])> {
        Vec::new()
    }
    /// Refuses a control period `dt` (s) this body cannot be stepped at, before a run starts
    /// (so that `check` refuses what the first [`Body::step`] would); any period by default.
    fn check_control_period(&self, _dt: f64) -> Result<(), Error> {
        Ok(())
    }
    /// Changes a parameter while running.
    fn set_param(&mut self, key: &str, _value: &Value) -> Result<(), Error> {
        Err(Error::Unsupported {
            what: format!("a run-time change of body.{key}"),
            reason: "this body has no parameter that can change during a run".into(),
        })
    }
}
