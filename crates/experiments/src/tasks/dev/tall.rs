//! `dev-tall-objects`: stage 3 of Lee, Meng & Chao 2007 (§4, docs/model/developmental.md D6).
//! Objects stand on the table from the first trial while contact sensing is still off. The
//! tall ones are higher than the arm's clearance: the blind hand meets them, pushes them, and
//! sooner or later sweeps them over the table's edge. The low ones pass under the arm and are
//! never touched. Nothing is learned from either: without contact sensing the agent feels
//! neither, so its maps keep only boundary fields.

use somalab_brains::develop::stages;
use somalab_brains::develop::{DevAgent, Encoding};
use somalab_core::{Cell, Error, Metrics, Sink, Table};

use super::experiments::{agent_config, arm, summaries, Row};
use super::trial::execute;
use crate::config::{Scenario, Section};
use somalab_brains::develop::params;

/// Default tall objects, joint angles (degrees): near the lateral edge, in front and at the far
/// edge of the workspace.
const TALL: [f64; 6] = [5.0, 20.0, 60.0, 10.0, 85.0, 40.0];
/// Default low objects: in the middle of the workspace, where the hand passes over them often.
const LOW: [f64; 4] = [45.0, 45.0, 60.0, 30.0];

fn pairs(task: &Section, key: &str, default: &[f64]) -> Result<Vec<[f64; 2]>, Error> {
    let v = task
        .numbers
        .get(key)
        .cloned()
        .unwrap_or_else(|| default.to_vec());
    if v.len() % 2 != 0 {
        return Err(Error::BadValue {
            key: format!("task.{key}"),
            value: format!("{} numbers", v.len()),
            expected: "pairs (q₁, q₂) of joint angles in degrees, one pair per object".into(),
        });
    }
    Ok(v.chunks(2).map(|c| [c[0], c[1]]).collect())
}

pub(super) fn run(
    sc: &Scenario,
    task: &Section,
    sink: &mut dyn Sink,
    m: &mut Metrics,
) -> Result<(), Error> {
    let world = super::DevTable::from_params(&task.params)?;
    let trials = super::DevTrials::from_params(&task.params)?.trials as usize;
    let enc = Encoding::from_name(&params::AgentParams::from_params(&task.params)?.encoding)?;
    let mut agent = DevAgent::new(agent_config(task, sc.seed(), enc, false)?)?;
    let mut body = arm(task)?;
    let tall = pairs(task, "tall", &TALL)?;
    let low = pairs(task, "low", &LOW)?;
    if world.object_height > world.gap {
        return Err(Error::BadValue {
            key: "task.object_height".into(),
            value: world.object_height.to_string(),
            expected: format!(
                "a height below the gap of {} so that the low objects pass under the arm",
                world.gap
            ),
        });
    }
    let mut kinds = Vec::new();
    for q in &tall {
        body.place(*q, world.object_radius, 2.0 * world.gap)?;
        kinds.push(true);
    }
    for q in &low {
        body.place(*q, world.object_radius, world.object_height)?;
        kinds.push(false);
    }
    let start: Vec<[f64; 2]> = body.objects.iter().map(|o| o.centre).collect();
    let mut rows = Vec::with_capacity(trials);
    let mut pushes = vec![0usize; kinds.len()];
    let mut removed_at: Vec<Option<usize>> = vec![None; kinds.len()];
    let mut lifted = None;
    for n in 1..=trials {
        let action = agent.select();
        let sensing = agent.contact_enabled;
        let ex = execute(&mut body, &action, sensing);
        for &id in &ex.pushed {
            pushes[id] += 1;
        }
        for &id in &ex.removed {
            removed_at[id].get_or_insert(n);
        }
        let rec = agent.observe(&ex.outcome);
        if rec.contact_lifted && lifted.is_none() {
            lifted = Some(n);
        }
        rows.push(Row { rec, ex });
    }
    let count = |tall_kind: bool, f: &dyn Fn(usize) -> bool| {
        (0..kinds.len())
            .filter(|&i| kinds[i] == tall_kind && f(i))
            .count() as f64
    };
    let moved = |i: usize| {
        let (a, b) = (start[i], body.objects[i].centre);
        (a[0] - b[0]).hypot(a[1] - b[1])
    };
    m.add(
        "tall.count",
        tall.len() as f64,
        "1",
        "tall objects (height 2 × the gap), on the table from trial 1",
    );
    m.add(
        "tall.removed",
        count(true, &|i| removed_at[i].is_some()),
        "1",
        "tall objects pushed off the table by the blind hand",
    );
    m.add(
        "tall.pushed",
        count(true, &|i| pushes[i] > 0),
        "1",
        "tall objects pushed at least once",
    );
    // Out of the arm's world: off the table, or where the probe can no longer meet it.
    let reach = |i: usize| {
        let o = &body.objects[i];
        !o.on_table || body.distance_to_reach(o.centre) > o.radius + body.cfg.probe_radius
    };
    m.add(
        "tall.out_of_reach",
        count(true, &reach),
        "1",
        "tall objects off the table or beyond the probe's reach at the end (the rapier table keeps pushed objects in its unreachable inner region)",
    );
    let last = (0..kinds.len())
        .filter(|&i| kinds[i])
        .filter_map(|i| removed_at[i])
        .max();
    m.add(
        "tall.last_removed_trial",
        last.map_or(f64::NAN, |t| t as f64),
        "trial",
        "trial by whose end the last tall object to leave had left",
    );
    m.explain(
        "tall.last_removed_trial",
        "no tall object left the table within the run's trials (task.trials)",
    );
    m.add(
        "low.count",
        low.len() as f64,
        "1",
        "low objects (below the arm's clearance)",
    );
    m.add(
        "low.untouched",
        count(false, &|i| {
            pushes[i] == 0 && moved(i) < 1e-6 && removed_at[i].is_none()
        }),
        "1",
        "low objects never pushed, moved or removed",
    );
    m.add(
        "low.largest_move",
        (0..kinds.len())
            .filter(|&i| !kinds[i])
            .map(moved)
            .fold(0.0, f64::max),
        "unit",
        "largest displacement of a low object over the run",
    );
    m.add(
        "constraint.contact_enabled_trial",
        lifted.map_or(f64::NAN, |t| t as f64),
        "trial",
        "trial at whose end the growth plateau lifted contact sensing",
    );
    m.explain(
        "constraint.contact_enabled_trial",
        "contact sensing stayed off for the whole run (the blind phase this experiment is about)",
    );
    let d = agent.driving;
    let final_rec = &rows[rows.len() - 1].rec;
    m.add(
        "fields.internal_final",
        final_rec.internal[d] as f64,
        "1",
        "internal fields of the driving map at the end (blind: none is learned from the objects)",
    );
    m.add(
        "fields.boundary_final",
        final_rec.boundary[d] as f64,
        "1",
        "boundary and body fields of the driving map at the end",
    );
    let st = stages::classify(&summaries(&rows));
    let s3: Vec<usize> = (0..st.len()).filter(|&t| st[t].contains(&3)).collect();
    m.add(
        "stages.first_trial_s3",
        s3.first().map_or(f64::NAN, |t| *t as f64 + 1.0),
        "trial",
        "first trial of stage 3 (an object pushed while contact sensing is off)",
    );
    m.explain(
        "stages.first_trial_s3",
        "no object was pushed blind in the run",
    );
    m.add(
        "stages.s3_trials",
        s3.len() as f64,
        "1",
        "trials classified as stage 3",
    );
    let mut table = Table::new(
        [
            "object",
            "kind",
            "q1_deg",
            "q2_deg",
            "pushes",
            "removed_trial",
            "moved",
        ]
        .iter()
        .map(|c| c.to_string())
        .collect::<Vec<_>>(),
    );
    for (i, q) in tall.iter().chain(&low).enumerate() {
        table.push(vec![
            Cell::Num(i as f64),
            if kinds[i] { "tall" } else { "low" }.into(),
            Cell::Num(q[0]),
            Cell::Num(q[1]),
            Cell::Num(pushes[i] as f64),
            removed_at[i].map_or(Cell::Text(String::new()), |t| Cell::Num(t as f64)),
            Cell::Num(moved(i)),
        ])?;
    }
    sink.table("objects", &table)?;
    super::experiments::write_log(sink, &rows)?;
    let fates: Vec<(String, Vec<(f64, f64)>)> = (0..kinds.len())
        .map(|i| {
            let path = rows
                .iter()
                .enumerate()
                .map(|(t, r)| {
                    let pushed_now = r.ex.pushed.contains(&i);
                    (
                        t as f64 + 1.0,
                        if pushed_now { 1.0 } else { 0.0 } + i as f64 * 1.5,
                    )
                })
                .collect();
            (
                format!("{} {i}", if kinds[i] { "tall" } else { "low" }),
                path,
            )
        })
        .collect();
    crate::out::figure(
        sink,
        "pushes.png",
        somalab_analysis::figures::lines(
            &format!(
                "{} — trials that pushed each object (steps up), contact sensing off",
                sc.name
            ),
            "trial",
            "object (offset) / pushed",
            &fates,
        ),
    )?;
    Ok(())
}
