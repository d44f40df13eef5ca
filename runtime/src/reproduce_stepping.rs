//! The report's stepping section: the `step_*` scenarios (the paper's robot
//! pushed at twice its standing limit) run standing and stepping, judged by the
//! stepping sweep's rule, with each stepping run's figures and replay.

use crate::outputs::{simulate_to_dir, OutputError, WrittenRun};
use crate::progress::RunProgress;
use crate::run::simulate;
use crate::scenario::Scenario;
use crate::sweep::bisect::verdict;
use crate::sweep::spec::Criterion;
use pushrec_codegen::Robot;
use std::fmt::Write as _;
use std::path::Path;

/// The stepping scenarios, in the report's order.
pub const STEP_SCENARIOS: [&str; 3] = ["step_diagonal", "step_sideways", "step_forward"];

/// The stepping sweep's survival rule (`sweeps/stepping/*.toml`).
pub fn stepping_criterion() -> Criterion {
    Criterion { speed: Some(0.01), ..Criterion::default() }
}

/// Appends the section to `md`; the runs go to `out/<scenario>/stepping`.
pub fn stepping_section(
    md: &mut String,
    scenarios: &Path,
    robot: &Robot,
    out: &Path,
) -> Result<(), crate::reproduce::ReproduceError> {
    let _ = writeln!(md, "## Stepping: pushed at twice the standing limit\n");
    let _ = writeln!(md, "The step supervisor (`gait::step`) lifts the foot the QP is unloading, or steps when the capture point leaves the support polygon, places the foot around the capture point within the leg's reach, and moves the base target to the new support. Each scenario is run standing (no `[stepping]`) and stepping; survival is the stepping sweep's rule: {}.\n", stepping_criterion().describe());
    let _ = writeln!(md, "| scenario | push | standing | stepping | steps | stance-foot cone violations | base at the end (m from the start) | least knee bend (rad) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    let mut figures = Vec::new();
    for name in STEP_SCENARIOS {
        let s = Scenario::load(&scenarios.join(format!("{name}.toml")))?;
        let standing = simulate(&Scenario { stepping: None, ..s.clone() }, robot, &mut |_| {})
            .map_err(OutputError::from)?;
        let dir = out.join(&s.name).join("stepping");
        let mut progress = RunProgress::new(format!("{name} (stepping)"));
        let run = simulate_to_dir(&s, robot, &dir, &mut |f| progress.update(f))?;
        progress.finish(run.output.ended_early.as_deref().unwrap_or("done"));
        let _ = writeln!(md, "{}", row(&s, &verdict_name(&standing), &run));
        figures.push((name, dir));
    }
    for (name, dir) in figures {
        let rel = dir.strip_prefix(out).unwrap_or(&dir).display().to_string();
        let _ = writeln!(md, "\n`{name}` ([replay]({rel}/replay.html)):\n\n![{name} top view]({rel}/fig_steps_top.png)\n![{name}]({rel}/fig_steps.png)");
    }
    let _ = writeln!(md);
    Ok(())
}

fn verdict_name(run: &crate::run::RunOutput) -> String {
    verdict(run, &stepping_criterion()).map_or("survives".into(), |f| format!("fails ({})", f.name()))
}

fn row(s: &Scenario, standing: &str, run: &WrittenRun) -> String {
    let out = &run.output;
    let last = out.samples.last();
    let steps = last.and_then(|x| x.stepping).map_or(0, |x| x.steps);
    let moved = last.map_or(f64::NAN, |x| x.q[0].hypot(x.q[1]));
    let violations: usize = run.metrics.cone_true.iter().map(|c| c.violations).sum();
    let knee = run.metrics.knees.iter().map(|k| k.least_bend).fold(f64::INFINITY, f64::min);
    let push = s.push.as_ref().map_or("none".into(), |p| {
        let angle = p.direction[1].atan2(p.direction[0]).to_degrees();
        format!("{:.1} N for {} s at {angle:.0}°", p.force, p.duration)
    });
    format!(
        "| `{}` | {push} | {standing} | {} | {steps} | {violations} | {moved:.3} | {knee:.3} |",
        s.name,
        verdict_name(out)
    )
}
