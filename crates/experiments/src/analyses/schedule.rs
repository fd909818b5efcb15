//! The analyses' times checked against the run before it starts (issue 18, classes 3 and 4):
//! a window that starts after the run's end, or an analysis of events none of which happen
//! within the run, is refused by `check` and `run` alike instead of leaving metrics without
//! values or failing once the run is over.

use somalab_core::{Action, Error};

use crate::config::Scenario;

fn after_end(key: &str, at: f64, duration: f64) -> Error {
    Error::BadValue {
        key: key.into(),
        value: format!("{at} s"),
        expected: format!(
            "a time within the run (before run.duration = {duration} s): lower it, or lengthen \
             the run"
        ),
    }
}

/// Refuses analysis times at or after the run's end, and event analyses without events
/// inside the run.
pub fn check(sc: &Scenario) -> Result<(), Error> {
    let d = sc.duration();
    let events_of = |wanted: &dyn Fn(&Action) -> bool| {
        sc.events
            .iter()
            .filter(|e| e.at < d && wanted(&e.action))
            .count()
    };
    for sec in &sc.analyses {
        let k = sec.kind.as_str();
        match k {
            "wheel" => {
                let p = super::WheelAnalysis::from_params(&sec.params)?;
                if p.from >= d {
                    return Err(after_end("analysis.wheel.from", p.from, d));
                }
                if p.hint_at >= d {
                    return Err(after_end("analysis.wheel.hint_at", p.hint_at, d));
                }
            }
            "handshake" => {
                let p = super::HandshakeAnalysis::from_params(&sec.params)?;
                if p.release >= d {
                    return Err(after_end("analysis.handshake.release", p.release, d));
                }
                if p.from >= p.release {
                    return Err(Error::BadValue {
                        key: "analysis.handshake.from".into(),
                        value: format!("{} s", p.from),
                        expected: format!(
                            "a time before analysis.handshake.release ({} s)",
                            p.release
                        ),
                    });
                }
            }
            "camera" => {
                let p = super::CameraAnalysis::from_params(&sec.params)?;
                if p.from >= d {
                    return Err(after_end("analysis.camera.from", p.from, d));
                }
            }
            "window" => {
                let p = super::WindowAnalysis::from_params(&sec.params)?;
                if p.from >= d {
                    return Err(after_end("analysis.window.from", p.from, d));
                }
                if p.to <= p.from {
                    return Err(Error::BadValue {
                        key: "analysis.window.to".into(),
                        value: format!("{} s", p.to),
                        expected: format!("a time after analysis.window.from ({} s)", p.from),
                    });
                }
            }
            "recall" if events_of(&|a| matches!(a, Action::Recall { .. })) == 0 => {
                return Err(no_events("recall", "`recall` events", d));
            }
            "dummy"
                if events_of(&|a| matches!(a, Action::Set { key, .. } if key == "dummy")) == 0 =>
            {
                return Err(no_events("dummy", "`set body.dummy` events", d));
            }
            _ => {}
        }
    }
    Ok(())
}

fn no_events(kind: &str, what: &str, d: f64) -> Error {
    Error::missing(
        format!("analysis `{kind}`"),
        format!("{what} before the run's end ({d} s)"),
        "schedule them within run.duration, or lengthen the run",
    )
}
