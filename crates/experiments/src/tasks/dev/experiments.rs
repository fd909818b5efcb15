//! dev-stages, dev-scales, dev-encodings and dev-spindle.

use somalab_analysis::figures::{self, Segment};
use somalab_bodies::dev_arm::{DevArm, DevArmConfig, TablePhysics};
use somalab_brains::develop::params;
use somalab_brains::develop::stages::{self, TrialSummary};
use somalab_brains::develop::{
    Action, AgentConfig, ArmGeometry, DevAgent, Encoding, FieldKind, StopReason, TrialRecord,
};
use somalab_core::{Cell, Error, Sink, Table};

use super::trial::{execute, Executed};
use crate::config::{Scenario, Section};
use somalab_core::Metrics;

/// One logged trial.
pub(super) struct Row {
    pub(super) rec: TrialRecord,
    pub(super) ex: Executed,
}

pub(super) fn agent_config(
    task: &Section,
    seed: u64,
    encoding: Encoding,
    coarse_to_fine: bool,
) -> Result<AgentConfig, Error> {
    // The task's resolved parameters hold the agent's keys; it picks the encoding itself.
    Ok(AgentConfig {
        encoding,
        coarse_to_fine,
        ..params::agent_config(&task.params, seed)?
    })
}

pub(super) fn arm(task: &Section) -> Result<DevArm, Error> {
    let p = &super::DevTable::from_params(&task.params)?;
    DevArm::new(DevArmConfig {
        gap: p.gap,
        table_margin: p.table_margin,
        physics: if p.table.as_str() == "geometric" {
            TablePhysics::Geometric
        } else {
            TablePhysics::Rapier
        },
        ..Default::default()
    })
}

/// Object positions (joint angles, degrees): A, B; A, B moved; C, D.
fn object_positions(task: &Section) -> Result<Vec<[f64; 2]>, Error> {
    let v = task.numbers.get("objects").cloned().unwrap_or_else(|| {
        vec![
            55.0, 40.0, 30.0, 70.0, 70.0, 25.0, 20.0, 50.0, 45.0, 60.0, 80.0, 60.0,
        ]
    });
    if v.len() != 12 {
        return Err(Error::BadValue {
            key: "task.objects".into(),
            value: format!("{} numbers", v.len()),
            expected: "12 numbers: (q₁, q₂) in degrees of A and B, of A and B moved, of C and D"
                .into(),
        });
    }
    Ok(v.chunks(2).map(|c| [c[0], c[1]]).collect())
}

/// Runs `trials` trials; objects follow the schedule when `objects` is true.
pub(super) fn run_trials(
    task: &Section,
    cfg: AgentConfig,
    objects: bool,
) -> Result<(Vec<Row>, DevAgent, DevArm), Error> {
    let p = &super::DevTable::from_params(&task.params)?;
    let s = &super::DevSchedule::from_params(&task.params)?;
    let trials = super::DevTrials::from_params(&task.params)?.trials as u32;
    let mut agent = DevAgent::new(cfg)?;
    let mut body = arm(task)?;
    let pos = object_positions(task)?;
    let (r, h) = (p.object_radius, p.object_height);
    if h > p.gap && objects {
        return Err(Error::BadValue {
            key: "task.object_height".into(),
            value: h.to_string(),
            expected: format!(
                "a height below the gap of {} so that the low objects pass under the arm",
                p.gap
            ),
        });
    }
    let tall_at = s.tall_object_trial as u32;
    // Validate every position now, so a bad one fails before the run.
    for q in &pos {
        let mut probe = arm(task)?;
        probe.place(*q, r, h)?;
    }
    let paper = s.schedule.as_str() == "paper";
    let mut lift: Option<u32> = None;
    let mut ids: Vec<usize> = Vec::new();
    let mut rows = Vec::with_capacity(trials as usize);
    for n in 1..=trials {
        if objects && s.tall_object && n == tall_at {
            body.place([75.0, 20.0], r, 2.0 * p.gap)?;
        }
        if objects {
            let at = |k: u32| match (paper, lift) {
                (true, _) => n == [106, 180, 400][k as usize],
                (false, Some(l)) => n == l + [6, 80, 300][k as usize],
                _ => false,
            };
            if at(0) {
                ids.push(body.place(pos[0], r, h)?);
                ids.push(body.place(pos[1], r, h)?);
            }
            if at(1) && ids.len() >= 2 {
                body.move_object(ids[0], pos[2])?;
                body.move_object(ids[1], pos[3])?;
            }
            if at(2) {
                ids.push(body.place(pos[4], r, h)?);
                ids.push(body.place(pos[5], r, h)?);
            }
        }
        let action = agent.select();
        let sensing = agent.contact_enabled;
        let ex = execute(&mut body, &action, sensing);
        let rec = agent.observe(&ex.outcome);
        if rec.contact_lifted {
            lift = Some(n);
        }
        rows.push(Row { rec, ex });
    }
    Ok((rows, agent, body))
}

pub(super) fn summaries(rows: &[Row]) -> Vec<TrialSummary> {
    rows.iter()
        .map(|r| {
            let a = &r.rec.action;
            TrialSummary {
                body_move: matches!(a, Action::Reflex)
                    || matches!(
                        a,
                        Action::Directed {
                            kind: FieldKind::Body,
                            ..
                        }
                    ),
                spontaneous_limit: matches!(a, Action::Spontaneous { .. })
                    && r.ex.outcome.stop == StopReason::Limit,
                blind_push: r.ex.blind_push,
                contact_stop: r.ex.outcome.stop == StopReason::Contact,
                directed_contact: if matches!(a, Action::Directed { .. }) && r.ex.outcome.touch {
                    r.ex.touched
                } else {
                    None
                },
            }
        })
        .collect()
}

fn kind_name(k: FieldKind) -> &'static str {
    match k {
        FieldKind::Body => "body",
        FieldKind::Boundary => "boundary",
        FieldKind::Internal => "internal",
    }
}

fn motor_traces(title: &str, rows: &[&Row]) -> Result<Vec<u8>, figures::FigureError> {
    let mut groups: Vec<(String, Vec<Segment>)> = ["reflex", "directed", "spontaneous"]
        .iter()
        .map(|n| (n.to_string(), Vec::new()))
        .collect();
    for r in rows {
        let e = r.ex.outcome.extent;
        groups[r.rec.action.code() as usize]
            .1
            .push(((0.0, 0.0), (e[0], e[1])));
    }
    groups.retain(|g| !g.1.is_empty());
    figures::segment_groups(
        title,
        ("motor extent d₁ (s)", "motor extent d₂ (s)"),
        &groups,
        true,
    )
}

fn fields_cartesian(
    title: &str,
    rows: &[&Row],
    geometry: &ArmGeometry,
) -> Result<Vec<u8>, figures::FigureError> {
    let mut groups: Vec<(String, Vec<Segment>)> = Vec::new();
    for kind in [FieldKind::Body, FieldKind::Boundary, FieldKind::Internal] {
        let pts: Vec<Segment> = rows
            .iter()
            .filter(|r| r.rec.created_kind == Some(kind))
            .map(|r| ((r.ex.hand[0], r.ex.hand[1]), (r.ex.hand[0], r.ex.hand[1])))
            .collect();
        if !pts.is_empty() {
            groups.push((format!("{} fields", kind_name(kind)), pts));
        }
    }
    let lim = geometry.limit;
    let arm: Vec<Segment> = [[0.0, 0.0], [lim, lim], [lim, 0.0]]
        .iter()
        .flat_map(|&q| {
            let e = geometry.elbow(q);
            let h = geometry.hand(q);
            [((0.0, 0.0), (e[0], e[1])), ((e[0], e[1]), (h[0], h[1]))]
        })
        .collect();
    groups.push(("arm at rest, full on, forward".into(), arm));
    figures::segment_groups(
        title,
        ("X (towards the body centre)", "Y (forward)"),
        &groups,
        true,
    )
}

fn stages_metrics(m: &mut Metrics, rows: &[Row]) -> Vec<Vec<u8>> {
    let st = stages::classify(&summaries(rows));
    let seq = stages::sequence(&st);
    m.add_list(
        "stages.sequence",
        &seq.iter().map(|&s| f64::from(s)).collect::<Vec<_>>(),
        "1",
        "behaviour stages (1–6, docs/model/developmental.md D4) in the order of their first appearance",
    );
    m.add(
        "stages.in_order",
        f64::from(u8::from(seq == [1, 2, 3, 4, 5, 6])),
        "1",
        "1 when the six stages first appear in the paper's order",
    );
    for k in 1..=6u8 {
        let first = st
            .iter()
            .position(|s| s.contains(&k))
            .map_or(f64::NAN, |t| t as f64 + 1.0);
        m.add(
            &format!("stages.first_trial_s{k}"),
            first,
            "trial",
            "first trial at which the stage's rule holds",
        );
        m.explain(
            &format!("stages.first_trial_s{k}"),
            "the stage's rule held at no trial of the run: more trials (task.trials) may reach it",
        );
    }
    st
}

fn stages_figure(title: &str, st: &[Vec<u8>]) -> Result<Vec<u8>, figures::FigureError> {
    let groups: Vec<(String, Vec<Segment>)> = (1..=6u8)
        .map(|k| {
            let segs = st
                .iter()
                .enumerate()
                .filter(|(_, s)| s.contains(&k))
                .map(|(t, _)| ((t as f64 + 0.5, k as f64), (t as f64 + 1.5, k as f64)))
                .collect();
            (format!("stage {k}"), segs)
        })
        .filter(|g: &(String, Vec<Segment>)| !g.1.is_empty())
        .collect();
    figures::segment_groups(title, ("trial", "stage"), &groups, false)
}

/// The trial log as a table (`trials`): one row per trial.
pub(super) fn write_log(sink: &mut dyn Sink, rows: &[Row]) -> Result<(), Error> {
    let mut t = Table::new([
        "trial",
        "action",
        "drive1",
        "drive2",
        "stop",
        "q1",
        "q2",
        "hand_x",
        "hand_y",
        "point_x",
        "point_y",
        "touch",
        "touched",
        "blind_push",
        "created_small",
        "created_medium",
        "created_large",
        "created_kind",
        "changed",
        "global_excitation",
        "boundary_driving",
        "internal_driving",
        "contact_enabled",
        "driving_diameter_index",
    ]);
    let flag = |b: bool| Cell::Num(f64::from(u8::from(b)));
    for r in rows {
        let a = &r.rec;
        let d = a.action.drive();
        t.push(vec![
            Cell::Num(a.trial as f64),
            ["reflex", "directed", "spontaneous"][a.action.code() as usize].into(),
            d[0].into(),
            d[1].into(),
            format!("{:?}", r.ex.outcome.stop).into(),
            r.ex.outcome.q[0].into(),
            r.ex.outcome.q[1].into(),
            r.ex.hand[0].into(),
            r.ex.hand[1].into(),
            a.point[0].into(),
            a.point[1].into(),
            flag(r.ex.outcome.touch),
            r.ex.touched.map_or(String::new(), |i| i.to_string()).into(),
            flag(r.ex.blind_push),
            flag(a.created[0]),
            flag(a.created[1]),
            flag(a.created[2]),
            a.created_kind.map_or("", kind_name).into(),
            flag(a.changed),
            a.global_excitation.into(),
            Cell::Num(a.boundary[a.driving] as f64),
            Cell::Num(a.internal[a.driving] as f64),
            flag(a.contact_enabled),
            Cell::Num(a.driving as f64),
        ])?;
    }
    sink.table("trials", &t)
}

fn dev_stages(
    sc: &Scenario,
    task: &Section,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    let enc = Encoding::from_name(&params::AgentParams::from_params(&task.params)?.encoding)?;
    let cfg = agent_config(task, sc.seed(), enc, false)?;
    let (rows, agent, body) = run_trials(task, cfg, true)?;
    let d = agent.driving;
    let n = rows.len();
    let at = |t: usize| &rows[t.min(n) - 1].rec;
    let possible = agent.possible_boundary(d);
    if n >= 100 {
        m.add(
            "fields.boundary_at_trial_100",
            at(100).boundary[d] as f64,
            "1",
            "boundary and body fields of the driving map after trial 100 (paper: 54)",
        );
        m.add(
            "fields.boundary_fraction_at_trial_100",
            at(100).boundary[d] as f64 / possible as f64,
            "1",
            "of the boundary fields the driving map can have (paper: ≈ 0.85)",
        );
    }
    m.add(
        "fields.boundary_possible",
        possible as f64,
        "1",
        "lattice sites on the far edges of the joint box (docs/model/developmental.md §2.1)",
    );
    let lift = rows
        .iter()
        .find(|r| r.rec.contact_lifted)
        .map(|r| r.rec.trial);
    m.add(
        "constraint.contact_enabled_trial",
        lift.map_or(f64::NAN, f64::from),
        "trial",
        "trial at whose end the growth plateau lifted contact sensing (paper: before 106)",
    );
    m.explain(
        "constraint.contact_enabled_trial",
        "the growth plateau never lifted contact sensing within the run's trials (task.trials)",
    );
    let before = rows
        .iter()
        .take_while(|r| !r.rec.contact_enabled)
        .map(|r| r.rec.internal[d])
        .max()
        .unwrap_or(0);
    m.add(
        "fields.internal_before_contact",
        before as f64,
        "1",
        "internal fields while contact sensing was off (paper: none)",
    );
    for t in [180usize, 250, 400] {
        if n >= t {
            m.add(
                &format!("fields.internal_at_trial_{t}"),
                at(t).internal[d] as f64,
                "1",
                "internal fields of the driving map",
            );
        }
    }
    m.add(
        "fields.internal_final",
        rows[n - 1].rec.internal[d] as f64,
        "1",
        "internal fields of the driving map at the end",
    );
    m.add(
        "fields.boundary_final",
        rows[n - 1].rec.boundary[d] as f64,
        "1",
        "boundary and body fields of the driving map at the end",
    );
    let growth = |kind_internal: bool, a: usize, b: usize| -> f64 {
        if n < b {
            return f64::NAN;
        }
        let v = |t: usize| if kind_internal { at(t).internal[d] } else { at(t).boundary[d] } as f64;
        v(b) - v(a)
    };
    m.add(
        "fields.boundary_growth_80_105",
        growth(false, 80, 105),
        "1",
        "new boundary fields over trials 80–105 (a plateau: few or none)",
    );
    m.add(
        "fields.internal_growth_106_180",
        growth(true, 106, 180),
        "1",
        "new internal fields after the objects appear",
    );
    m.add(
        "fields.internal_growth_180_250",
        growth(true, 180, 250),
        "1",
        "new internal fields after the objects move",
    );
    m.add(
        "fields.internal_growth_330_400",
        growth(true, 330, 400),
        "1",
        "new internal fields before C and D (a plateau: few)",
    );
    m.add(
        "fields.internal_growth_400_500",
        growth(true, 400, 500),
        "1",
        "new internal fields after C and D appear",
    );
    for span in [
        "boundary_growth_80_105",
        "internal_growth_106_180",
        "internal_growth_180_250",
        "internal_growth_330_400",
        "internal_growth_400_500",
    ] {
        m.explain(
            &format!("fields.{span}"),
            "the run has fewer trials than the span's last (task.trials)",
        );
    }
    let count = |c: u8| rows.iter().filter(|r| r.rec.action.code() == c).count() as f64;
    m.add("actions.reflex", count(0), "1", "reflex trials");
    m.add("actions.directed", count(1), "1", "directed trials");
    m.add("actions.spontaneous", count(2), "1", "spontaneous trials");
    let first_reflexes = rows
        .iter()
        .take_while(|r| r.rec.action == Action::Reflex)
        .count();
    m.add(
        "actions.reflex_at_start",
        first_reflexes as f64,
        "1",
        "reflex trials before the first other action (docs/model/developmental.md D1: ≥ 3)",
    );
    let removed: usize = rows.iter().map(|r| r.ex.removed.len()).sum();
    m.add(
        "objects.pushed_off",
        removed as f64,
        "1",
        "objects pushed off the table",
    );
    m.add(
        "objects.blind_pushes",
        rows.iter().filter(|r| r.ex.blind_push).count() as f64,
        "1",
        "trials that pushed an object while contact sensing was off",
    );
    // Attention among the objects after C and D arrive (Fig. 9).
    let sum = summaries(&rows);
    let late: Vec<usize> = sum
        .iter()
        .skip(400)
        .filter_map(|s| s.directed_contact)
        .collect();
    let distinct: std::collections::BTreeSet<usize> = late.iter().copied().collect();
    let switches = late.windows(2).filter(|w| w[0] != w[1]).count();
    m.add(
        "attention.directed_contacts_after_400",
        late.len() as f64,
        "1",
        "directed trials ending on an object after trial 400",
    );
    m.add(
        "attention.objects_after_400",
        distinct.len() as f64,
        "1",
        "distinct objects touched by directed trials after trial 400",
    );
    m.add(
        "attention.switch_share_after_400",
        if late.len() > 1 { switches as f64 / (late.len() - 1) as f64 } else { f64::NAN },
        "1",
        "share of consecutive directed contacts that move to another object (off-diagonal of the transition matrix)",
    );
    m.explain(
        "attention.switch_share_after_400",
        "fewer than two directed contacts after trial 400: no transition to count",
    );
    let st = stages_metrics(m, &rows);
    write_log(sink, &rows)?;
    let geometry = agent.cfg.geometry;
    let all: Vec<&Row> = rows.iter().collect();
    let first: Vec<&Row> = rows.iter().take(100).collect();
    crate::out::figure(
        sink,
        "motor_traces_first_100.png",
        motor_traces(
            &format!("{} — motor space, trials 1–100 (Fig. 4)", sc.name),
            &first,
        ),
    )?;
    let after: Vec<&Row> = rows
        .iter()
        .filter(|r| r.rec.contact_enabled)
        .take(100)
        .collect();
    if !after.is_empty() {
        crate::out::figure(
            sink,
            "motor_traces_after_contact.png",
            motor_traces(
                &format!("{} — motor space after contact sensing (Fig. 6)", sc.name),
                &after,
            ),
        )?;
    }
    crate::out::figure(
        sink,
        "fields_first_100.png",
        fields_cartesian(
            &format!(
                "{} — fields in Cartesian space, trials 1–100 (Fig. 5)",
                sc.name
            ),
            &first,
            &geometry,
        ),
    )?;
    crate::out::figure(
        sink,
        "fields_all.png",
        fields_cartesian(
            &format!(
                "{} — fields in Cartesian space, all trials (Fig. 7)",
                sc.name
            ),
            &all,
            &geometry,
        ),
    )?;
    let series = |f: &dyn Fn(&TrialRecord) -> f64| {
        rows.iter()
            .map(|r| (r.rec.trial as f64, f(&r.rec)))
            .collect::<Vec<_>>()
    };
    let mut lines = vec![
        (
            "boundary + body".to_string(),
            series(&|r| r.boundary[d] as f64),
        ),
        ("internal".to_string(), series(&|r| r.internal[d] as f64)),
    ];
    let top = rows[n - 1].rec.boundary[d].max(rows[n - 1].rec.internal[d]) as f64;
    for (name, t) in [
        ("objects A, B (106)", 106.0),
        ("moved (180)", 180.0),
        ("C, D (400)", 400.0),
    ] {
        if (t as usize) <= n {
            lines.push((name.into(), vec![(t, 0.0), (t, top)]));
        }
    }
    if let Some(l) = lift {
        lines.push((
            format!("contact lifted ({l})"),
            vec![(l as f64, 0.0), (l as f64, top)],
        ));
    }
    crate::out::figure(
        sink,
        "growth.png",
        figures::lines(
            &format!("{} — field growth (Fig. 8)", sc.name),
            "trial",
            "fields of the medium map",
            &lines,
        ),
    )?;
    let scan: Vec<(f64, f64)> = sum
        .iter()
        .enumerate()
        .filter_map(|(t, s)| s.directed_contact.map(|o| (t as f64 + 1.0, o as f64)))
        .collect();
    if !scan.is_empty() {
        crate::out::figure(
            sink,
            "attention.png",
            figures::lines(
                &format!("{} — object of each directed contact (Fig. 9)", sc.name),
                "trial",
                "object index",
                &[("directed contacts".into(), scan)],
            ),
        )?;
    }
    crate::out::figure(
        sink,
        "stages.png",
        stages_figure(&format!("{} — behaviour stages", sc.name), &st),
    )?;
    let _ = body;
    Ok(())
}

fn dev_scales(
    sc: &Scenario,
    task: &Section,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    let enc = Encoding::from_name(&params::AgentParams::from_params(&task.params)?.encoding)?;
    let cfg = agent_config(task, sc.seed(), enc, true)?;
    let (rows, agent, _) = run_trials(task, cfg, false)?;
    let switches: Vec<u32> = rows
        .iter()
        .filter(|r| r.rec.scale_switched)
        .map(|r| r.rec.trial)
        .collect();
    m.add_list(
        "scales.switch_trials",
        &switches.iter().map(|&t| f64::from(t)).collect::<Vec<_>>(),
        "trial",
        "trials at whose end the driving map switched finer, 40 → 20 → 10 (paper: 34 and 68)",
    );
    m.add(
        "scales.switches",
        switches.len() as f64,
        "1",
        "scale switches (two: coarse to fine)",
    );
    for (k, &t) in switches.iter().enumerate() {
        let r = &rows[t as usize - 1].rec;
        for (i, name) in ["small", "medium", "large"].iter().enumerate() {
            let fill = (r.boundary[i] + r.internal[i]) as f64 / agent.possible_boundary(i) as f64;
            m.add(
                &format!("scales.switch_{}.{name}_filled", k + 1),
                fill,
                "1",
                "fields of this map over its possible boundary fields at the switch",
            );
        }
    }
    write_log(sink, &rows)?;
    let series = |i: usize| {
        rows.iter()
            .map(|r| {
                (
                    r.rec.trial as f64,
                    (r.rec.boundary[i] + r.rec.internal[i]) as f64,
                )
            })
            .collect::<Vec<_>>()
    };
    let dia = [
        agent.cfg.diameters[0],
        agent.cfg.diameters[1],
        agent.cfg.diameters[2],
    ];
    crate::out::figure(
        sink,
        "scales.png",
        figures::stacked(
            &format!("{} — coarse to fine (Fig. 13)", sc.name),
            "trial",
            &[
                (
                    "fields".into(),
                    vec![
                        (format!("d = {}", dia[2]), series(2)),
                        (format!("d = {}", dia[1]), series(1)),
                        (format!("d = {}", dia[0]), series(0)),
                    ],
                ),
                (
                    "driving field size".into(),
                    vec![(
                        "driving map".into(),
                        rows.iter()
                            .map(|r| (r.rec.trial as f64, dia[r.rec.driving]))
                            .collect(),
                    )],
                ),
            ],
        ),
    )?;
    Ok(())
}

fn dev_encodings(
    sc: &Scenario,
    task: &Section,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    use somalab_analysis::orbit::similarity_fit;
    let mut points: Vec<(Encoding, Vec<[f64; 2]>)> = Vec::new();
    let geometry = ArmGeometry::default();
    let lim = geometry.limit;
    // Correspondence marks: the same six arm postures in every encoding.
    let marks: Vec<[f64; 2]> = vec![
        [lim, 0.0],
        [lim, 0.5 * lim],
        [lim, lim],
        [0.5 * lim, lim],
        [0.0, lim],
        [0.5 * lim, 0.5 * lim],
    ];
    let mut boundary_q: Vec<[f64; 2]> = Vec::new();
    for enc in Encoding::ALL {
        let cfg = agent_config(task, sc.seed(), enc, false)?;
        let (rows, agent, _) = run_trials(task, cfg, false)?;
        let d = agent.driving;
        let r = &rows[rows.len() - 1].rec;
        let name = enc.name();
        m.add(
            &format!("encodings.{name}.boundary_fields"),
            r.boundary[d] as f64,
            "1",
            "boundary and body fields of the driving map at the end",
        );
        m.add(
            &format!("encodings.{name}.boundary_fraction"),
            r.boundary[d] as f64 / agent.possible_boundary(d) as f64,
            "1",
            "of the possible boundary fields",
        );
        // Boundary end postures in order along the far edge: q₁ = limit (q₂ rising), then
        // q₂ = limit (q₁ falling).
        let mut ends: Vec<[f64; 2]> = rows
            .iter()
            .filter(|x| x.rec.created[d] && x.rec.created_kind != Some(FieldKind::Internal))
            .map(|x| x.ex.outcome.q)
            .collect();
        let along = |q: &[f64; 2]| {
            if q[0] >= lim - 1e-9 {
                q[1]
            } else {
                2.0 * lim - q[0]
            }
        };
        ends.sort_by(|a, b| along(a).total_cmp(&along(b)));
        let pts: Vec<[f64; 2]> = ends.iter().map(|q| agent.point(*q)).collect();
        // Continuity: postures that are neighbours along the edge (under 0.1 rad apart) stay
        // within two field diameters on the map.
        let dia = agent.maps[d].diameter;
        let pairs: Vec<(usize, usize)> = (1..ends.len())
            .filter(|&k| along(&ends[k]) - along(&ends[k - 1]) < 0.1)
            .map(|k| (k - 1, k))
            .collect();
        let near = pairs
            .iter()
            .filter(|(a, b)| (pts[*a][0] - pts[*b][0]).hypot(pts[*a][1] - pts[*b][1]) <= 2.0 * dia)
            .count();
        m.add(
            &format!("encodings.{name}.continuity"),
            near as f64 / pairs.len().max(1) as f64,
            "1",
            "share of boundary postures under 0.1 rad apart along the edge whose fields lie within two field diameters on the map",
        );
        let segs: Vec<Segment> = pts
            .windows(2)
            .map(|w| ((w[0][0], w[0][1]), (w[1][0], w[1][1])))
            .collect();
        let nodes: Vec<(f64, f64)> = marks
            .iter()
            .map(|q| agent.point(*q))
            .map(|p| (p[0], p[1]))
            .collect();
        let all_pts: Vec<(f64, f64)> = agent.maps[d]
            .sensory
            .keys()
            .map(|s| agent.maps[d].centre(*s))
            .map(|c| (c[0], c[1]))
            .collect();
        let file = format!("map_{name}");
        crate::out::figure(
            sink,
            format!("{file}.png"),
            figures::points_and_segments(
                &format!(
                    "{} — {name} encoding: fields, boundary order, six marked postures (Fig. 10)",
                    sc.name
                ),
                "S₁ (sheet units)",
                "S₂ (sheet units)",
                &all_pts,
                &nodes,
                &segs,
            ),
        )?;
        if enc == Encoding::Joint {
            boundary_q = ends.clone();
        }
        if enc == Encoding::Cartesian {
            sensory_motor_figure(sc, &agent, d, &ends, sink)?;
        }
        points.push((enc, Vec::new()));
    }
    // Procrustes residual between every pair of encodings, on the same postures.
    for (a, _) in &points {
        for (b, _) in &points {
            if a >= b {
                continue;
            }
            let ca = somalab_brains::develop::Calibration::new(*a, &geometry, 320.0);
            let cb = somalab_brains::develop::Calibration::new(*b, &geometry, 320.0);
            let pa: Vec<[f64; 2]> = boundary_q.iter().map(|q| ca.point(&geometry, *q)).collect();
            let pb: Vec<[f64; 2]> = boundary_q.iter().map(|q| cb.point(&geometry, *q)).collect();
            let f = similarity_fit(&pb, &pa, true);
            let r = somalab_analysis::orbit::rms_radius(&pb).max(1e-12);
            m.add(
                &format!("procrustes.{}_{}", a.name(), b.name()),
                f.residual_after / r,
                "1",
                "RMS residual of the best similarity map between the two encodings' boundary fields, over the target's RMS radius",
            );
            let dist = super::distortion::between(&ca, &cb, &geometry);
            let key = |k: &str| format!("distortion.{}_{}.{k}", a.name(), b.name());
            for (name, values, what) in [
                ("sigma_ratio", &dist.sigma_ratio, "σ_max/σ_min of the Jacobian of the map between the sheets (1: shapes kept)"),
                ("area_log", &dist.area_log, "|ln| of the local area ratio |det J| over its mean (0: areas scaled as on average)"),
                ("local_procrustes", &dist.local_procrustes, "RMS residual of a similarity fit of each field's 3 × 3 neighbourhood, over its RMS radius"),
            ] {
                let (med, p90) = super::distortion::median_p90(values);
                m.add(&key(&format!("{name}_median")), med, "1", &format!("median over the fields: {what}"));
                m.add(&key(&format!("{name}_p90")), p90, "1", &format!("90th percentile over the fields: {what}"));
            }
        }
    }
    distortion_figure(sc, &geometry, sink)?;
    Ok(())
}

/// Fig. 3: the Cartesian encoding's sensory map and the motor map of the same experience, side
/// by side; the boundary fields joined in their order along the edge in both.
fn sensory_motor_figure(
    sc: &Scenario,
    agent: &DevAgent,
    d: usize,
    ends: &[[f64; 2]],
    sink: &mut dyn Sink,
) -> Result<(), Error> {
    let map = &agent.maps[d];
    let sensory: Vec<(f64, f64)> = map
        .sensory
        .keys()
        .map(|s| map.centre(*s))
        .map(|c| (c[0], c[1]))
        .collect();
    let motor: Vec<(f64, f64)> = map
        .sensory
        .values()
        .map(|f| (f.extent[0], f.extent[1]))
        .collect();
    // The boundary fields in edge order, as sites, then as their two points.
    let mut order: Vec<(u32, u32)> = Vec::new();
    for q in ends {
        let s = map.winner(agent.point(*q));
        if map.sensory.contains_key(&s) && order.last() != Some(&s) {
            order.push(s);
        }
    }
    let chain = |f: &dyn Fn((u32, u32)) -> (f64, f64)| -> Vec<Segment> {
        order.windows(2).map(|w| (f(w[0]), f(w[1]))).collect()
    };
    let s_chain = chain(&|s| {
        let c = map.centre(s);
        (c[0], c[1])
    });
    let m_chain = chain(&|s| {
        let e = map.sensory[&s].extent;
        (e[0], e[1])
    });
    let left = figures::points_and_segments(
        &format!("{} — sensory map (Cartesian encoding)", sc.name),
        "S₁ (sheet units)",
        "S₂ (sheet units)",
        &sensory,
        &[],
        &s_chain,
    )?;
    let right = figures::points_and_segments(
        "motor map of the same fields (Fig. 3)",
        "motor extent d₁ (s)",
        "motor extent d₂ (s)",
        &motor,
        &[],
        &m_chain,
    )?;
    crate::out::figure(
        sink,
        "sensory_motor.png",
        figures::side_by_side(&[left, right]),
    )
}

/// The singular-value ratio of each encoding against the joint encoding, field by field.
fn distortion_figure(sc: &Scenario, g: &ArmGeometry, sink: &mut dyn Sink) -> Result<(), Error> {
    use super::distortion::{between, CELLS};
    let joint = somalab_brains::develop::Calibration::new(Encoding::Joint, g, 320.0);
    let data: Vec<(String, Vec<f64>)> = [Encoding::Shoulder, Encoding::Body, Encoding::Cartesian]
        .iter()
        .map(|e| {
            let c = somalab_brains::develop::Calibration::new(*e, g, 320.0);
            let d = between(&joint, &c, g);
            // Heat maps draw their first row on top: put the largest q₂ there.
            let flipped = (0..CELLS)
                .rev()
                .flat_map(|r| d.sigma_ratio[r * CELLS..(r + 1) * CELLS].to_vec())
                .map(|v| v.log10())
                .collect();
            (
                format!("{} against joint: log10 σ_max/σ_min", e.name()),
                flipped,
            )
        })
        .collect();
    let heats: Vec<figures::Heat> = data
        .iter()
        .map(|(label, v)| figures::Heat {
            label: label.clone(),
            rows: CELLS,
            cols: CELLS,
            data: v,
            axes: ("q₁ cell", "q₂ cell"),
        })
        .collect();
    crate::out::figure(
        sink,
        "distortion.png",
        figures::heatmaps(
            &format!(
                "{} — per-field distortion against the joint encoding",
                sc.name
            ),
            &heats,
        ),
    )
}

fn line_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let slope = sxy / sxx;
    let res: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(a, b)| b - (my + slope * (a - mx)))
        .collect();
    let ss_res: f64 = res.iter().map(|r| r * r).sum();
    let ss_tot: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    (
        1.0 - ss_res / ss_tot,
        res.iter().fold(0.0, |m, r| m.max(r.abs())),
    )
}

/// Least squares of y on [1, x₁, x₂]: (R², max |residual|, fitted values).
fn plane_fit(x: &[[f64; 2]], y: &[f64]) -> (f64, f64, Vec<f64>) {
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for (xi, yi) in x.iter().zip(y) {
        let r = [1.0, xi[0], xi[1]];
        for i in 0..3 {
            b[i] += r[i] * yi;
            for j in 0..3 {
                a[i][j] += r[i] * r[j];
            }
        }
    }
    let m = nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
    let w = m
        .lu()
        .solve(&nalgebra::Vector3::from(b))
        .unwrap_or_default();
    let my = y.iter().sum::<f64>() / y.len() as f64;
    let res: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(xi, yi)| yi - (w[0] + w[1] * xi[0] + w[2] * xi[1]))
        .collect();
    let ss_res: f64 = res.iter().map(|r| r * r).sum();
    let ss_tot: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    let fitted = y.iter().zip(&res).map(|(v, r)| v - r).collect();
    (
        1.0 - ss_res / ss_tot,
        res.iter().fold(0.0, |m, r| m.max(r.abs())),
        fitted,
    )
}

fn dev_spindle(
    sc: &Scenario,
    task: &Section,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    let own = super::DevSpindleTask::from_params(&task.params)?;
    let (seg, ins) = (own.segment, own.insertion);
    // D10: θ from straight (0) to folded (180°).
    let theta: Vec<f64> = (0..=1800).map(|k| (k as f64 * 0.1).to_radians()).collect();
    let spindle = |t: f64| (ins * ins + seg * seg + 2.0 * ins * seg * t.cos()).sqrt();
    let dist = |t: f64| {
        (2.0 * seg * seg + 2.0 * seg * seg * t.cos())
            .max(0.0)
            .sqrt()
    };
    let (tmin, tmax) = (0.0, std::f64::consts::PI);
    let (lmin, lmax) = (spindle(tmax), spindle(tmin));
    // Both signals normalised to rise towards straight (where the distance is largest).
    let composite =
        |t: f64| 0.5 * ((tmax - t) / (tmax - tmin) + (spindle(t) - lmin) / (lmax - lmin));
    for (lo, hi) in [
        (0.0, 60.0),
        (60.0, 120.0),
        (120.0, 180.0),
        (0.0, 180.0),
        (0.0, 90.0),
    ] {
        let w: Vec<f64> = theta
            .iter()
            .copied()
            .filter(|t| t.to_degrees() >= lo - 1e-9 && t.to_degrees() <= hi + 1e-9)
            .collect();
        let d: Vec<f64> = w.iter().map(|&t| dist(t)).collect();
        let tag = format!("{}_{}", lo as u32, hi as u32);
        for (name, sig) in [
            ("joint", w.clone()),
            ("spindle", w.iter().map(|&t| spindle(t)).collect::<Vec<_>>()),
            (
                "composite",
                w.iter().map(|&t| composite(t)).collect::<Vec<_>>(),
            ),
        ] {
            let (r2, err) = line_fit(&sig, &d);
            m.add(&format!("spindle.{name}_{tag}.r2"), r2, "1", "R² of a straight-line fit of the shoulder–hand distance on this signal, θ in the window (degrees)");
            m.add(
                &format!("spindle.{name}_{tag}.max_error"),
                err,
                "unit",
                "largest |residual| of that fit",
            );
        }
    }
    let pts = |f: &dyn Fn(f64) -> f64| theta.iter().map(|&t| (f(t), dist(t))).collect::<Vec<_>>();
    let span = 2.0 * seg;
    crate::out::figure(
        sink,
        "spindle.png",
        figures::lines(
            &format!(
                "{} — shoulder–hand distance against three signals (Fig. 11)",
                sc.name
            ),
            "signal, scaled to [0, 2·segment]",
            "shoulder–hand distance",
            &[
                (
                    "joint angle".into(),
                    pts(&|t| (tmax - t) / (tmax - tmin) * span),
                ),
                (
                    "spindle length".into(),
                    pts(&|t| (spindle(t) - lmin) / (lmax - lmin) * span),
                ),
                ("composite".into(), pts(&|t| composite(t) * span)),
            ],
        ),
    )?;
    // D11: body–hand distance over the joint box, against (q₁, q₂) and two stretch signals.
    let g = ArmGeometry::default();
    let mut q = Vec::new();
    let mut stretch_medial = Vec::new();
    let mut stretch_lateral = Vec::new();
    let mut db = Vec::new();
    let n = 90;
    for i in 0..=n {
        for j in 0..=n {
            let qq = [g.limit * i as f64 / n as f64, g.limit * j as f64 / n as f64];
            let (t1, t2) = (std::f64::consts::PI - qq[0], qq[1]);
            let le = (401.0 + 40.0 * t2.cos()).sqrt();
            stretch_medial.push([le, (401.0 - 40.0 * t1.cos()).sqrt()]);
            stretch_lateral.push([le, (401.0 + 40.0 * t1.cos()).sqrt()]);
            let h = g.hand(qq);
            db.push((g.base - h[0]).hypot(h[1]));
            q.push(qq);
        }
    }
    let mut fig12 = Vec::new();
    for (name, x) in [
        ("joint", &q),
        ("stretch", &stretch_medial),
        ("stretch_lateral_origin", &stretch_lateral),
    ] {
        let (r2, err, fitted) = plane_fit(x, &db);
        if name != "stretch_lateral_origin" {
            let pts: Vec<Segment> = db
                .iter()
                .zip(&fitted)
                .map(|(a, b)| ((*a, *b), (*a, *b)))
                .collect();
            fig12.push((format!("{name} fit (R² {r2:.3})"), pts));
        }
        m.add(&format!("body.{name}.r2"), r2, "1", "R² of a linear fit of the body–hand distance on the two signals (docs/model/developmental.md §7, D11)");
        m.add(
            &format!("body.{name}.max_error"),
            err,
            "unit",
            "largest |residual| of that fit",
        );
    }
    crate::out::figure(
        sink,
        "body_hand.png",
        figures::segment_groups(
            &format!(
                "{} — body–hand distance, fitted against actual (Fig. 12)",
                sc.name
            ),
            ("actual body–hand distance", "linear fit"),
            &fig12,
            true,
        ),
    )?;
    Ok(())
}

/// Runs the experiment of `task.kind`.
pub fn run(sc: &Scenario, task: &Section, sink: &mut dyn Sink) -> Result<Metrics, Error> {
    let mut m = Metrics::default();
    match task.kind.as_str() {
        "dev-stages" => dev_stages(sc, task, sink, &mut m)?,
        "dev-scales" => dev_scales(sc, task, sink, &mut m)?,
        "dev-encodings" => dev_encodings(sc, task, sink, &mut m)?,
        "dev-spindle" => dev_spindle(sc, task, sink, &mut m)?,
        "dev-tall-objects" => super::tall::run(sc, task, sink, &mut m)?,
        "dev-field-size" => super::field_size::run(sc, task, sink, &mut m)?,
        "dev-robustness" => super::robustness::run(sc, task, sink, &mut m)?,
        other => {
            return Err(Error::Other(format!(
                "unknown developmental task `{other}`"
            )))
        }
    }
    Ok(m)
}
