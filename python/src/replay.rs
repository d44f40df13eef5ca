//! `write_replay`: the `replay.html` of runs recorded elsewhere (the MuJoCo
//! cross-check), written by the same `pushrec::report::write_replay` as the
//! pages of `pushrec simulate` and `reproduce`.

use crate::arrays::stacked;
use crate::simulate::load_scenario;
use nalgebra::{Matrix3, Vector3};
use pushrec::outputs::{replay_ground, report_tolerance};
use pushrec::record::Sample;
use pushrec::report::{self, ReplayRun, ReportError};
use pushrec_codegen::Robot;
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;

/// The keys a run dict may hold.
const RUN_KEYS: [&str; 11] = [
    "label",
    "t",
    "q",
    "force_true",
    "force_predicted",
    "edge_moments",
    "push",
    "base_desired",
    "push_point",
    "stance",
    "swing_target",
];

/// write_replay(path, scenario, runs, title=None) -> None
///
/// Writes the replay page ``path`` (``replay.html``) of ``runs`` on the
/// scenario's ground (path or dict, as for :class:`Controller`), as ``pushrec
/// simulate`` writes it for its own runs; two or more runs are drawn overlaid
/// or side by side. Each run is a dict with ``label`` (str), ``t`` (N,) s,
/// strictly increasing, ``q`` (N, 18) and ``force_true`` (N, 4, 3) (ground
/// on each foot, world, N); optionally ``force_predicted`` (N, 4, 3, world,
/// N), ``edge_moments`` (N, 4, N·m, edges 41, 34, 23, 12) and ``push`` (N, 3,
/// world, N), left out of the drawing when not given; ``base_desired`` (N, 6),
/// by default the first base pose held (as the controller holds it);
/// ``push_point`` (3, base frame, m), by default the scenario's; ``stance``
/// (N, 4, float64: 1 = the foot is in the tick's stance set, 0 = it swings;
/// by default all four down) and ``swing_target`` (N, 4, 3, world, m; a
/// stance foot's row unused), so a run that steps is drawn with its support
/// triangle and its swing foot *in the air* rather than lifting off. Feet come
/// from the robot's kinematics at ``q``; slip and lift-off are judged from
/// ``force_true`` with the report's tolerance. Raises TypeError or ValueError
/// for bad runs (wrong shape, NaN, unknown key), OSError if the file cannot
/// be written.
#[pyfunction]
#[pyo3(signature = (path, scenario, runs, title=None))]
pub fn write_replay(
    py: Python<'_>,
    path: PathBuf,
    scenario: &Bound<'_, PyAny>,
    runs: &Bound<'_, PyAny>,
    title: Option<String>,
) -> PyResult<()> {
    let scenario = load_scenario(scenario, None, None)?;
    let robot = crate::built_robot()?;
    let ground = replay_ground(&scenario);
    let frame = Matrix3::from_fn(|r, c| ground.frame[r][c]);
    let default_point = scenario.push.as_ref().map_or([0.0; 3], |p| p.point);
    if runs.is_instance_of::<PyString>() || runs.is_instance_of::<PyDict>() {
        return Err(PyTypeError::new_err("runs must be a list of dicts, one per run"));
    }
    let recorded = runs
        .try_iter()
        .map_err(|_| PyTypeError::new_err("runs must be a list of dicts, one per run"))?
        .enumerate()
        .map(|(i, run)| recorded_run(&run?, &format!("runs[{i}]"), robot, &frame, ground.mu, default_point))
        .collect::<PyResult<Vec<_>>>()?;
    if recorded.is_empty() {
        return Err(PyValueError::new_err("runs is empty: give at least one run"));
    }
    let replay_runs: Vec<ReplayRun> = recorded
        .iter()
        .map(|r| ReplayRun {
            label: r.label.clone(),
            samples: &r.samples,
            push_point: r.push_point,
            reach_margin: scenario.control.reach_margin,
        })
        .collect();
    let title = title.unwrap_or_else(|| format!("{}: {}", scenario.name, scenario.description));
    let tolerance = report_tolerance(&scenario);
    py.detach(|| report::write_replay(&replay_runs, robot, &ground, &tolerance, &title, &path)).map_err(|e| {
        match e {
            ReportError::Io { .. } => PyOSError::new_err(e.to_string()),
            _ => PyValueError::new_err(e.to_string()),
        }
    })
}

/// A run of the caller's, as the samples the page is written from.
struct RecordedRun {
    label: String,
    samples: Vec<Sample>,
    push_point: [f64; 3],
}

/// Reads the run dict `obj` (named `name` in errors) into samples.
fn recorded_run(
    obj: &Bound<'_, PyAny>,
    name: &str,
    robot: &Robot,
    frame: &Matrix3<f64>,
    mu: f64,
    default_point: [f64; 3],
) -> PyResult<RecordedRun> {
    let dict = obj.cast::<PyDict>().map_err(|_| {
        let found = obj.get_type().name().map(|s| s.to_string()).unwrap_or_default();
        PyTypeError::new_err(format!("{name} must be a dict, found {found}"))
    })?;
    for key in dict.keys() {
        let key: String =
            key.extract().map_err(|_| PyTypeError::new_err(format!("{name}: keys must be strings")))?;
        if !RUN_KEYS.contains(&key.as_str()) {
            return Err(PyValueError::new_err(format!(
                "{name}: unknown key \"{key}\" (expected {})",
                RUN_KEYS.join(", ")
            )));
        }
    }
    let label: String = match dict.get_item("label")? {
        Some(v) => v.extract().map_err(|_| PyTypeError::new_err(format!("{name}.label must be a str")))?,
        None => return Err(PyValueError::new_err(format!("{name}: \"label\" is missing"))),
    };
    let columns = Columns::read(dict, name)?;
    let push_point = match dict.get_item("push_point")? {
        Some(v) => crate::arrays::vector::<3>(&v, &format!("{name}.push_point"))?,
        None => default_point,
    };
    let samples = columns.samples(robot, frame, mu);
    Ok(RecordedRun { label, samples, push_point })
}

/// A run's columns, flat row-major, each with `n` rows.
struct Columns {
    n: usize,
    t: Vec<f64>,
    q: Vec<f64>,
    force_true: Vec<f64>,
    force_predicted: Option<Vec<f64>>,
    edge_moments: Option<Vec<f64>>,
    push: Option<Vec<f64>>,
    base_desired: Option<Vec<f64>>,
    stance: Option<Vec<f64>>,
    swing_target: Option<Vec<f64>>,
}

impl Columns {
    fn read(dict: &Bound<'_, PyDict>, name: &str) -> PyResult<Columns> {
        let required = |key: &str, tail: &[usize]| -> PyResult<(usize, Vec<f64>)> {
            match dict.get_item(key)? {
                Some(v) => stacked(&v, &format!("{name}.{key}"), tail),
                None => Err(PyValueError::new_err(format!("{name}: \"{key}\" is missing"))),
            }
        };
        let (n, t) = required("t", &[])?;
        if n == 0 {
            return Err(PyValueError::new_err(format!("{name}.t is empty: a run needs at least one sample")));
        }
        if let Some(k) = t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(PyValueError::new_err(format!(
                "{name}.t must increase strictly: t[{}] = {} follows t[{k}] = {}",
                k + 1,
                t[k + 1],
                t[k]
            )));
        }
        let same_length = |key: &str, (rows, data): (usize, Vec<f64>)| -> PyResult<Vec<f64>> {
            if rows == n {
                Ok(data)
            } else {
                Err(PyValueError::new_err(format!("{name}.{key} has {rows} rows, {name}.t has {n}")))
            }
        };
        let optional = |key: &str, tail: &[usize]| -> PyResult<Option<Vec<f64>>> {
            dict.get_item(key)?
                .map(|v| same_length(key, stacked(&v, &format!("{name}.{key}"), tail)?))
                .transpose()
        };
        Ok(Columns {
            n,
            q: same_length("q", required("q", &[18])?)?,
            force_true: same_length("force_true", required("force_true", &[4, 3])?)?,
            force_predicted: optional("force_predicted", &[4, 3])?,
            edge_moments: optional("edge_moments", &[4])?,
            push: optional("push", &[3])?,
            base_desired: optional("base_desired", &[6])?,
            stance: optional("stance", &[4])?,
            swing_target: optional("swing_target", &[4, 3])?,
            t,
        })
        .and_then(|c| c.checked(name))
    }

    /// Refuses a `stance` entry other than 0 or 1 and a row with fewer than two feet down.
    fn checked(self, name: &str) -> PyResult<Columns> {
        if let Some(stance) = &self.stance {
            if let Some(k) = stance.iter().position(|&v| v != 0.0 && v != 1.0) {
                return Err(PyValueError::new_err(format!(
                    "{name}.stance[{}][{}] = {} must be 0 (swing) or 1 (stance)",
                    k / 4,
                    k % 4,
                    stance[k]
                )));
            }
            if let Some(row) = stance.chunks(4).position(|r| r.iter().sum::<f64>() < 2.0) {
                return Err(PyValueError::new_err(format!(
                    "{name}.stance[{row}] has fewer than two feet on the ground"
                )));
            }
        }
        Ok(self)
    }

    /// One sample per row; what was not given is NaN (not drawn), the feet
    /// from the kinematics at `q`, the local forces in the ground's `frame`.
    fn samples(&self, robot: &Robot, frame: &Matrix3<f64>, mu: f64) -> Vec<Sample> {
        let row = |data: &Option<Vec<f64>>, k: usize, width: usize| -> Vec<f64> {
            data.as_ref().map_or(vec![f64::NAN; width], |d| d[k * width..(k + 1) * width].to_vec())
        };
        let forces = |flat: &[f64]| -> [[f64; 3]; 4] {
            std::array::from_fn(|l| std::array::from_fn(|i| flat[3 * l + i]))
        };
        let local = |f: &[[f64; 3]; 4]| f.map(|f| (frame.transpose() * Vector3::from(f)).into());
        let first_pose: [f64; 6] = std::array::from_fn(|i| self.q[i]);
        let normal: [f64; 3] = frame.column(2).into();
        let knees = pushrec::run::Knees::of(robot);
        (0..self.n)
            .map(|k| {
                let q: [f64; 18] = std::array::from_fn(|i| self.q[18 * k + i]);
                let force_true = forces(&self.force_true[12 * k..12 * (k + 1)]);
                let force_predicted = forces(&row(&self.force_predicted, k, 12));
                let edge_moments = row(&self.edge_moments, k, 4);
                let push = row(&self.push, k, 3);
                let base_desired = match &self.base_desired {
                    Some(d) => std::array::from_fn(|i| d[6 * k + i]),
                    None => first_pose,
                };
                Sample {
                    t: self.t[k],
                    q,
                    base_desired,
                    force_true,
                    force_true_local: local(&force_true),
                    force_predicted,
                    force_predicted_local: local(&force_predicted),
                    edge_moments: std::array::from_fn(|e| edge_moments[e]),
                    mu,
                    feet: pushrec_sim::feet_of(robot, &q, &[normal; 4]).map(Into::into),
                    push: std::array::from_fn(|i| push[i]),
                    leg_reach: knees.reach(&q),
                    knee_bend: knees.bend(&q),
                    stance: match &self.stance {
                        Some(d) => std::array::from_fn(|l| d[4 * k + l] == 1.0),
                        None => [true; 4],
                    },
                    swing_target: match &self.swing_target {
                        Some(d) => std::array::from_fn(|l| std::array::from_fn(|i| d[12 * k + 3 * l + i])),
                        None => [[0.0; 3]; 4],
                    },
                    ..Sample::default()
                }
            })
            .collect()
    }
}
