//! The control tick and the generated kernels make no heap allocation after
//! set-up: counted with a global allocator over ticks on states recorded
//! from a pushed-robot simulation.

use pushrec::scenario::Scenario;
use pushrec_codegen::{KernelOutputs, Kernels, FLAT_GROUND};
use pushrec_control::{Backend, TorqueLaw};
use pushrec_control::{Controller, Fallback, TickError, TickInput};
use pushrec_generated::Generated;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Whether this thread's allocations are being counted (const-initialised: no allocation).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}
/// The counter is shared; only one test counts at a time.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread (other test threads are not counted).
fn count_allocations(f: impl FnOnce()) -> usize {
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::SeqCst)
}

fn scenario(law: TorqueLaw, backend: Backend) -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml");
    let mut s = Scenario::load(std::path::Path::new(path)).expect("case A loads");
    s.control.torque_law = law;
    s.control.backend = backend;
    s.duration = 1.5;
    s
}

/// Tick inputs recorded from a pushed run (the push acts from 0.5 s to 0.6 s).
fn recorded_inputs(s: &Scenario) -> Vec<TickInput> {
    let robot = pushrec_generated::built_robot().expect("robot");
    let run = pushrec::run::simulate(s, &robot, &mut |_| {}).expect("run");
    pushrec::run::replay_inputs(s, &run)
}

/// Allocations of one tick per input, after a first tick that finishes set-up.
fn allocations_over(c: &mut Controller<Generated>, inputs: &[TickInput]) -> usize {
    c.tick(&inputs[0]);
    count_allocations(|| {
        for input in inputs {
            std::hint::black_box(c.tick(input));
        }
    })
}

fn controller(s: &Scenario) -> Controller<Generated> {
    let robot = pushrec_generated::built_robot().expect("robot");
    Controller::new(s.controller_settings(&robot).expect("limits"), Generated, [0.0; 12])
}

#[test]
fn dense_tick_allocates_nothing_for_every_law() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let s = scenario(law, Backend::Dense);
        let inputs = recorded_inputs(&s);
        let n = allocations_over(&mut controller(&s), &inputs);
        assert_eq!(n, 0, "{law:?}: {n} allocations over {} ticks", inputs.len());
    }
}

/// Ticks recorded from `scenarios/lift_leg.toml`: four feet, then three (RF up,
/// pushed), the touch-down and four again; each stance set's solvers are set up
/// by `Controller::new`, so switching sets allocates nothing either.
#[test]
fn three_foot_ticks_allocate_nothing_for_every_law() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/lift_leg.toml");
    for law in [TorqueLaw::Paper, TorqueLaw::Consistent, TorqueLaw::Optimal] {
        let mut s = Scenario::load(std::path::Path::new(path)).expect("lift_leg loads");
        s.control.torque_law = law;
        let inputs = recorded_inputs(&s);
        let three = inputs.iter().filter(|i| i.stance.count() == 3).count();
        assert!(three > 1000, "{law:?}: only {three} three-foot ticks");
        let n = allocations_over(&mut controller(&s), &inputs);
        assert_eq!(n, 0, "{law:?}: {n} allocations over {} ticks, {three} on three feet", inputs.len());
        // Pushed far harder on three feet: the elastic QP of the triangle, still no allocation.
        if let Some(p) = &mut s.push {
            p.force = 800.0;
        }
        let inputs = recorded_inputs(&s);
        let mut c = controller(&s);
        let elastic = inputs
            .iter()
            .filter(|i| i.stance.count() == 3 && c.tick(i).diagnostics.fallback == Fallback::Elastic)
            .count();
        assert!(elastic > 0, "{law:?}: the hard push never took the triangle's elastic QP");
        let n = allocations_over(&mut controller(&s), &inputs);
        assert_eq!(n, 0, "{law:?}: {n} allocations with {elastic} elastic three-foot ticks");
    }
}

/// Ticks recorded from `scenarios/step_forward.toml` pushed at 1.3× the
/// standing limit with pair steps on: four feet, a diagonal pair in the air
/// (two feet down, the line support's QP), three as the pair lands, four again.
#[test]
fn two_foot_ticks_allocate_nothing() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/step_forward.toml");
    let mut s = Scenario::load(std::path::Path::new(path)).expect("step_forward loads");
    s.push.as_mut().expect("a push").force = 607.75;
    s.stepping.as_mut().expect("stepping").pair_steps = true;
    s.duration = 1.0;
    let inputs = recorded_inputs(&s);
    let two = inputs.iter().filter(|i| i.stance.count() == 2).count();
    assert!(two > 100, "only {two} two-foot ticks");
    let n = allocations_over(&mut controller(&s), &inputs);
    assert_eq!(n, 0, "{n} allocations over {} ticks, {two} on two feet", inputs.len());
}

#[test]
fn generated_kernels_allocate_nothing() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let robot = pushrec_generated::built_robot().expect("robot");
    let q = robot.stance_q([0.0, 0.0, 0.4, 0.1, -0.1, 0.2]);
    let qd = [0.3; 18];
    let mut out = Box::<KernelOutputs>::default();
    let n = count_allocations(|| {
        for _ in 0..100 {
            Generated.all(&q, &qd, &FLAT_GROUND, &mut out);
            Generated.mass_matrix(&q, &mut out.mass_matrix);
            Generated.coriolis(&q, &qd, &mut out.coriolis);
            Generated.edge_rows(&q, &qd, &FLAT_GROUND, &mut out.edge_gain, &mut out.edge_offset);
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn clarabel_tick_allocates_once_per_solve_and_a_few_more() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    for law in [TorqueLaw::Paper, TorqueLaw::Optimal] {
        let s = scenario(law, Backend::Clarabel);
        let inputs = recorded_inputs(&s);
        let mut c = controller(&s);
        let elastic = inputs.iter().filter(|i| c.tick(i).diagnostics.fallback == Fallback::Elastic).count();
        let solves = inputs.len() + elastic;
        let n = allocations_over(&mut controller(&s), &inputs);
        println!(
            "clarabel backend, {law:?}: {n} heap allocations over {} ticks, {elastic} elastic",
            inputs.len()
        );
        // One allocation per Clarabel solve (inside `solve`), a few more, and the
        // set-up of the elastic problem's Clarabel solver on the elastic ticks
        // (measured: 1629 over 1500 ticks with 3 elastic ones, paper law).
        let bound = solves + solves / 50 + 80 * elastic;
        assert!(n >= inputs.len() && n <= bound, "{law:?}: {n} over {solves} solves ({elastic} elastic)");
    }
}

#[test]
fn the_elastic_fallback_allocates_nothing() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    for law in [TorqueLaw::Paper, TorqueLaw::Optimal] {
        let mut s = scenario(law, Backend::Dense);
        if let Some(p) = &mut s.push {
            p.force = 3000.0;
        }
        let inputs = recorded_inputs(&s);
        let mut c = controller(&s);
        let fallbacks: Vec<Fallback> = inputs.iter().map(|i| c.tick(i).diagnostics.fallback).collect();
        assert!(
            fallbacks.contains(&Fallback::Elastic),
            "{law:?}: the recorded run never took the elastic QP"
        );
        let n = allocations_over(&mut controller(&s), &inputs);
        assert_eq!(n, 0, "{law:?}: {n} allocations over {} ticks with fallbacks", inputs.len());
    }
}

#[test]
fn refused_states_allocate_nothing() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let s = scenario(TorqueLaw::Optimal, Backend::Dense);
    let robot = pushrec_generated::built_robot().expect("robot");
    let good = TickInput {
        q: robot.stance_q([0.0, 0.0, 0.3735, 0.0, 0.0, 0.0]),
        qd: [0.0; 18],
        base_desired: [0.0, 0.0, 0.3735, 0.0, 0.0, 0.0],
        base_rate_desired: [0.0; 6],
        contact_frames: [nalgebra::Matrix3::identity(); 4],
        ..TickInput::default()
    };
    let mut nan = good.clone();
    nan.qd[9] = f64::NAN;
    let mut stretched = good.clone();
    (stretched.q[7], stretched.q[8]) = (0.0, 0.0);
    let mut far = good.clone();
    far.q[0] = 1e20;
    let mut c = controller(&s);
    assert_eq!(c.tick(&nan).diagnostics.error, Some(TickError::NonFiniteState));
    assert!(matches!(c.tick(&stretched).diagnostics.error, Some(TickError::SingularLeg(_))));
    assert!(matches!(c.tick(&far).diagnostics.error, Some(TickError::StateOutOfBounds { .. })));
    let inputs: Vec<TickInput> = (0..400).map(|k| [&good, &nan, &stretched, &far][k % 4].clone()).collect();
    let n = allocations_over(&mut c, &inputs);
    assert_eq!(n, 0, "{n} allocations over refused and good ticks");
}

/// The allocations of the footwork (step supervisor or crawl gait) and the
/// controller ticked on the states of a run of the scenario at `path`
/// (relative to the repository) cut to `duration` s: (allocations, ticks with
/// a foot in the air, ticks).
fn footwork_allocations(path: &str, duration: f64) -> (usize, usize, usize) {
    use pushrec::footwork::Footwork;
    use pushrec_sim::{standing_state, Ground};
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path);
    let mut s = Scenario::load(&path).expect("scenario loads");
    s.duration = duration;
    let robot = pushrec_generated::built_robot().expect("robot");
    let run = pushrec::run::simulate(&s, &robot, &mut |_| {}).expect("run");
    let inputs = pushrec::run::replay_inputs(&s, &run);
    let ground = Ground::new(&s.terrain);
    let q0 = standing_state(&robot, &ground);
    let target: [f64; 6] = std::array::from_fn(|i| q0[i]);
    let first = &run.samples[0];
    let mut footwork = Footwork::of(&s, &robot, &ground, (&q0, &target), &first.feet).expect("footwork");
    let mut c = controller(&s);
    c.tick(&inputs[0]);
    let mut swinging = 0;
    let n = count_allocations(|| {
        for (x, input) in run.samples.iter().zip(&inputs) {
            let normals = x.force_predicted.map(|f| f[2]);
            let base = (&std::array::from_fn(|i| x.q[i]), &std::array::from_fn(|i| x.qd[i]));
            let command = footwork.tick(x.t, base, &x.feet, &x.stance, &normals);
            swinging += usize::from(!command.stance.is_all());
            std::hint::black_box(c.tick(&TickInput { stance: command.stance, ..*input }));
        }
    });
    (n, swinging, inputs.len())
}

/// A diagonal push at twice the standing limit with `[stepping]`
/// (`scenarios/step_diagonal.toml`): the step supervisor and the controller,
/// ticked on the run's states through its standing, swinging and touch-down
/// ticks, allocate nothing.
#[test]
fn stepping_ticks_allocate_nothing() {
    let (n, swinging, ticks) = footwork_allocations("scenarios/step_diagonal.toml", 1.5);
    assert!(swinging > 100, "only {swinging} ticks with a foot in the air");
    assert_eq!(n, 0, "{n} allocations over {ticks} ticks, {swinging} swinging");
}

/// The crawl gait walking forward (`scenarios/walk_forward.toml`, its first
/// 4 s: the command schedule, shifts, swings and touch-downs of every leg) and
/// the controller allocate nothing.
#[test]
fn walking_ticks_allocate_nothing() {
    let (n, swinging, ticks) = footwork_allocations("scenarios/walk_forward.toml", 4.0);
    assert!(swinging > 1000, "only {swinging} ticks with a foot in the air");
    assert_eq!(n, 0, "{n} allocations over {ticks} ticks, {swinging} swinging");
}

/// The crawl on soft ground (`scenarios/walk_soft.toml`, its first 3 s), whose
/// controller bounds each foot's load rate and damps the stance feet, and
/// whose swings end in a slow approach, allocates nothing either.
#[test]
fn soft_ground_walking_ticks_allocate_nothing() {
    let (n, swinging, ticks) = footwork_allocations("scenarios/walk_soft.toml", 3.0);
    assert!(swinging > 500, "only {swinging} ticks with a foot in the air");
    assert_eq!(n, 0, "{n} allocations over {ticks} ticks, {swinging} swinging");
}
