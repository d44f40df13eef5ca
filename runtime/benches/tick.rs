//! Control-tick latency: 100 000 ticks on states recorded from a pushed run
//! (case A, all three torque laws, both QP backends), with p50 / p99 / max,
//! heap allocations per tick, and the split into kernels, assembly and QP
//! (the QP's p99 too: its iterations depend on the state, so it sets the tail).
//! The dense backend also runs without the reach rows (`control.reach_rows =
//! false`) on the same states, so the rows' cost is read side by side; and
//! the states of a `lift_leg` run give three feet down beside four, and the
//! states of a `step_diagonal` run the tick during a step's swing and those of
//! a `walk_forward` run the tick while walking (each with the gait's own tick
//! beside it).
//!
//! `cargo bench -p pushrec --bench tick` (writes `bench/tick.md`).

use pushrec::scenario::Scenario;
use pushrec_codegen::{KernelOutputs, Kernels, FLAT_GROUND};
use pushrec_control::{Backend, TorqueLaw};
use pushrec_control::{Controller, TickInput};
use pushrec_generated::Generated;
use std::alloc::{GlobalAlloc, Layout, System};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const TICKS: usize = 100_000;

fn recorded(s: &Scenario) -> Vec<TickInput> {
    let robot = pushrec_generated::built_robot().expect("robot");
    let run = pushrec::run::simulate(s, &robot, &mut |_| {}).expect("run");
    pushrec::run::replay_inputs(s, &run)
}

fn percentile(sorted: &[u64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize] as f64 * 1e-3
}

/// Latency of `TICKS` ticks (µs: p50, p99, max, and the p99 over the states of
/// each state's fastest pass), allocations per tick, and the QP time (µs: p50, p99).
///
/// The inputs are cycled, so every state is ticked about `TICKS / inputs.len()`
/// times; its fastest pass is its own cost with the machine's interruptions
/// mostly removed, and the p99 of those separates the states' cost from noise.
fn measure(c: &mut Controller<Generated>, inputs: &[TickInput]) -> ([f64; 4], f64, [f64; 2]) {
    let mut latency = Vec::with_capacity(TICKS);
    let mut qp = Vec::with_capacity(TICKS);
    let mut fastest = vec![u64::MAX; inputs.len()];
    c.tick(&inputs[0]);
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for k in 0..TICKS {
        let state = k % inputs.len();
        let started = Instant::now();
        let out = c.tick(&inputs[state]);
        let ns = started.elapsed().as_nanos() as u64;
        latency.push(ns);
        fastest[state] = fastest[state].min(ns);
        qp.push(out.diagnostics.qp_time_ns);
    }
    let allocations = (ALLOCATIONS.load(Ordering::Relaxed) - before) as f64 / TICKS as f64;
    latency.sort_unstable();
    qp.sort_unstable();
    fastest.sort_unstable();
    (
        [
            percentile(&latency, 0.5),
            percentile(&latency, 0.99),
            percentile(&latency, 1.0),
            percentile(&fastest, 0.99),
        ],
        allocations,
        [percentile(&qp, 0.5), percentile(&qp, 0.99)],
    )
}

fn kernels_median(inputs: &[TickInput]) -> f64 {
    let mut out = Box::<KernelOutputs>::default();
    let mut t = Vec::with_capacity(TICKS);
    for k in 0..TICKS {
        let x = &inputs[k % inputs.len()];
        let started = Instant::now();
        Generated.all(&x.q, &x.qd, &FLAT_GROUND, &mut out);
        std::hint::black_box(&out);
        t.push(started.elapsed().as_nanos() as u64);
    }
    t.sort_unstable();
    percentile(&t, 0.5)
}

/// Three feet down beside four: the states of one `lift_leg` run split by
/// stance set, each part cycled through its own controller (dense backend,
/// reach rows on), every law.
fn stance_sets(robot: &pushrec_codegen::Robot, md: &mut String) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/lift_leg.toml");
    let base = Scenario::load(std::path::Path::new(path)).expect("lift_leg");
    let _ = writeln!(md, "\n## Three feet down beside four\n");
    let _ = writeln!(md, "The states of one `lift_leg` run (RF up from 1.3 s to its touch-down; pushed on three feet), split by stance set, dense backend, reach rows on, {TICKS} ticks each.\n");
    let _ = writeln!(md, "| law | feet down | states | p50 | p99 | p99 of fastest | max | allocations / tick | QP (median) | QP (p99) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let mut s = base.clone();
        s.control.torque_law = law;
        let inputs = recorded(&s);
        for feet in [4, 3] {
            let part: Vec<TickInput> = inputs.iter().filter(|i| i.stance.count() == feet).cloned().collect();
            let mut c = Controller::new(s.controller_settings(robot).expect("limits"), Generated, [0.0; 12]);
            let ([p50, p99, max, fastest99], allocations, [qp, qp99]) = measure(&mut c, &part);
            let line = format!(
                "| {law:?} | {feet} | {} | {p50:.2} | {p99:.2} | {fastest99:.2} | {max:.1} | {allocations:.2} | {qp:.2} | {qp99:.2} |",
                part.len()
            );
            println!("{line}");
            let _ = writeln!(md, "{line}");
        }
    }
}

/// A run whose feet a gait decides: its file, how much of it, the section's
/// heading and text, and the planner's name in the table.
struct GaitRun {
    file: &'static str,
    duration: f64,
    heading: &'static str,
    text: &'static str,
    planner: &'static str,
}

/// During a step (`step_diagonal`, pushed diagonally at twice the standing
/// limit, one step) and while walking (`walk_forward`): the controller's
/// tick on the run's states split by stance set, and the gait's own tick.
const GAIT_RUNS: [GaitRun; 2] = [
    GaitRun {
        file: "step_diagonal.toml",
        duration: 2.0,
        heading: "During a step",
        text: "The states of one `step_diagonal` run (2 s; pushed diagonally at twice the standing limit, RH swings)",
        planner: "step supervisor",
    },
    GaitRun {
        file: "walk_forward.toml",
        duration: 6.0,
        heading: "While walking",
        text: "The states of one `walk_forward` run (its first 6 s: the crawl gait at 0.11 m/s, ten steps)",
        planner: "crawl gait",
    },
];

fn gait_section(robot: &pushrec_codegen::Robot, md: &mut String, g: &GaitRun) {
    use pushrec::footwork::Footwork;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(g.file);
    let mut s = Scenario::load(&path).expect("scenario");
    s.duration = g.duration;
    let run = pushrec::run::simulate(&s, robot, &mut |_| {}).expect("run");
    let inputs = pushrec::run::replay_inputs(&s, &run);
    let _ = writeln!(md, "\n## {}\n", g.heading);
    let _ = writeln!(md, "{}, split by stance set, the scenario's `optimal` law, dense backend, {TICKS} ticks each; then the {}'s tick alone on the run's states.\n", g.text, g.planner);
    let _ = writeln!(md, "| what | feet down | states | p50 | p99 | p99 of fastest | max | allocations / tick | QP (median) | QP (p99) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for feet in [4, 3] {
        let part: Vec<TickInput> = inputs.iter().filter(|i| i.stance.count() == feet).cloned().collect();
        let mut c = Controller::new(s.controller_settings(robot).expect("limits"), Generated, [0.0; 12]);
        let ([p50, p99, max, fastest99], allocations, [qp, qp99]) = measure(&mut c, &part);
        let line = format!(
            "| controller tick | {feet} | {} | {p50:.2} | {p99:.2} | {fastest99:.2} | {max:.1} | {allocations:.2} | {qp:.2} | {qp99:.2} |",
            part.len()
        );
        println!("{line}");
        let _ = writeln!(md, "{line}");
    }
    let ground = pushrec_sim::Ground::new(&s.terrain);
    let q0 = pushrec_sim::standing_state(robot, &ground);
    let target: [f64; 6] = std::array::from_fn(|i| q0[i]);
    let mut latency = Vec::with_capacity(TICKS);
    let mut allocations = 0;
    while latency.len() < TICKS {
        // Each pass over the run starts a fresh planner (set-up, not counted).
        let mut footwork =
            Footwork::of(&s, robot, &ground, (&q0, &target), &run.samples[0].feet).expect("footwork");
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        for x in run.samples.iter().take(TICKS - latency.len()) {
            let normals = x.force_predicted.map(|f| f[2]);
            let base = (&std::array::from_fn(|i| x.q[i]), &std::array::from_fn(|i| x.qd[i]));
            let started = Instant::now();
            std::hint::black_box(footwork.tick(x.t, base, &x.feet, &x.stance, &normals));
            latency.push(started.elapsed().as_nanos() as u64);
        }
        allocations += ALLOCATIONS.load(Ordering::Relaxed) - before;
    }
    let allocations = allocations as f64 / TICKS as f64;
    latency.sort_unstable();
    let (p50, p99, max) = (percentile(&latency, 0.5), percentile(&latency, 0.99), percentile(&latency, 1.0));
    let line = format!(
        "| {} tick | 4 and 3 | {} | {p50:.3} | {p99:.3} | – | {max:.1} | {allocations:.2} | – | – |",
        g.planner,
        run.samples.len()
    );
    println!("{line}");
    let _ = writeln!(md, "{line}");
}

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml");
    let base = Scenario::load(std::path::Path::new(path)).expect("case A");
    let robot = pushrec_generated::built_robot().expect("robot");
    let mut md = String::from("# Control tick latency\n\n");
    let _ = writeln!(md, "{TICKS} ticks on the 8000 states of a case A run (push 250 N), cycled. Times in µs; the machine is shared, so compare rows, not runs.\n");
    let _ = writeln!(md, "p99 of fastest: the p99 over the states of each state's fastest of its passes (the states' own cost, most machine noise removed).\n");
    let _ = writeln!(md, "| law | backend | reach rows | p50 | p99 | p99 of fastest | max | allocations / tick | kernels (median) | QP (median) | QP (p99) | assembly + torques (p50 − kernels − QP) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let mut s = base.clone();
        s.control.torque_law = law;
        let inputs = recorded(&s);
        let kernels = kernels_median(&inputs);
        for (backend, rows) in [(Backend::Dense, true), (Backend::Dense, false), (Backend::Clarabel, true)] {
            (s.control.backend, s.control.reach_rows) = (backend, rows);
            let mut c = Controller::new(s.controller_settings(&robot).expect("limits"), Generated, [0.0; 12]);
            let ([p50, p99, max, fastest99], allocations, [qp, qp99]) = measure(&mut c, &inputs);
            let rows = if rows { "on" } else { "off" };
            let line = format!(
                "| {law:?} | {backend:?} | {rows} | {p50:.2} | {p99:.2} | {fastest99:.2} | {max:.1} | {allocations:.2} | {kernels:.2} | {qp:.2} | {qp99:.2} | {:.2} |",
                (p50 - kernels - qp).max(0.0)
            );
            println!("{line}");
            let _ = writeln!(md, "{line}");
        }
    }
    stance_sets(&robot, &mut md);
    for g in &GAIT_RUNS {
        gait_section(&robot, &mut md, g);
    }
    let out = concat!(env!("CARGO_MANIFEST_DIR"), "/../bench/tick.md");
    if let Err(e) = std::fs::write(out, md) {
        eprintln!("cannot write {out}: {e}");
    }
}
