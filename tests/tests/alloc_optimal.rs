//! The kernels for optimal control make no heap allocation: counted with a
//! global allocator over calls of each kernel on a set of states (the
//! portable builds too, and the composed `forward_dynamics_derivatives`,
//! whose temporaries are fixed-size arrays on the stack).

use pushrec_codegen::{
    FdDerivativeOutputs, ForwardDynamicsParts, Kernels, RneaDerivativeOutputs, StanceMapDerivativeOutputs,
    FLAT_GROUND,
};
use pushrec_generated::{kernels, Generated};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Whether this thread's allocations are counted (const-initialised: no allocation).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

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

/// Allocations made by `f` on this thread.
fn count_allocations(f: impl FnOnce()) -> usize {
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::SeqCst)
}

/// Deterministic states around the stance (no allocation to make them later).
fn states() -> Vec<([f64; 18], [f64; 18], [f64; 12])> {
    let robot = pushrec_generated::built_robot().expect("the built robot loads");
    (0..32)
        .map(|k| {
            let t = k as f64;
            let mut q = robot.stance_q([0.0, 0.0, 0.4, 0.0, 0.0, 0.0]);
            let qd = std::array::from_fn(|i| (t + i as f64).sin());
            for (i, x) in q.iter_mut().enumerate() {
                *x += 0.3 * (0.7 * t + i as f64).cos();
            }
            (q, qd, std::array::from_fn(|i| 20.0 * (t * 1.3 + i as f64).sin()))
        })
        .collect()
}

#[test]
fn kernels_for_optimal_control_allocate_nothing() {
    // The counter sees an allocation when there is one.
    assert_eq!(count_allocations(|| drop(std::hint::black_box(Vec::<u8>::with_capacity(8)))), 1);
    let states = states();
    let mut inverse = Box::new([[0.0; 18]; 18]);
    let mut qdd = [0.0; 18];
    let mut rnea = Box::<RneaDerivativeOutputs>::default();
    let mut contact = Box::new([[0.0; 18]; 18]);
    let mut fd = Box::<FdDerivativeOutputs>::default();
    let mut factors = Box::<ForwardDynamicsParts>::default();
    let mut factors_portable = Box::<ForwardDynamicsParts>::default();
    let mut stance = Box::<StanceMapDerivativeOutputs>::default();
    let mut stance_portable = Box::<StanceMapDerivativeOutputs>::default();
    type Call<'a> = Box<dyn FnMut(&[f64; 18], &[f64; 18], &[f64; 12]) + 'a>;
    let calls: Vec<(&str, Call)> = vec![
        ("mass_matrix_inverse", Box::new(|q, _, _| Generated.mass_matrix_inverse(q, &mut inverse))),
        (
            "mass_matrix_inverse_portable",
            Box::new(|q, _, _| kernels::mass_matrix_inverse_portable(q, &mut [[0.0; 18]; 18])),
        ),
        (
            "forward_dynamics",
            Box::new(|q, qd, f| Generated.forward_dynamics(q, qd, f, f, &FLAT_GROUND, &mut qdd)),
        ),
        (
            "forward_dynamics_portable",
            Box::new(|q, qd, f| {
                kernels::forward_dynamics_portable(q, qd, f, f, &FLAT_GROUND, &mut [0.0; 18])
            }),
        ),
        (
            "forward_dynamics_parts",
            Box::new(|q, qd, f| Generated.forward_dynamics_parts(q, qd, f, f, &FLAT_GROUND, &mut factors)),
        ),
        (
            "forward_dynamics_parts_portable",
            Box::new(|q, qd, f| {
                kernels::forward_dynamics_parts_portable(q, qd, f, f, &FLAT_GROUND, &mut factors_portable)
            }),
        ),
        ("rnea_derivatives", Box::new(|q, qd, _| Generated.rnea_derivatives(q, qd, qd, &mut rnea))),
        (
            "contact_force_derivatives",
            Box::new(|q, _, f| Generated.contact_force_derivatives(q, f, &FLAT_GROUND, &mut contact)),
        ),
        (
            "stance_map_derivatives",
            Box::new(|q, qd, f| {
                let betadd = std::array::from_fn(|i| f[i]);
                Generated.stance_map_derivatives(q, qd, &betadd, &FLAT_GROUND, &mut stance)
            }),
        ),
        (
            "stance_map_derivatives_portable",
            Box::new(|q, qd, f| {
                let betadd = std::array::from_fn(|i| f[i]);
                kernels::stance_map_derivatives_portable(q, qd, &betadd, &FLAT_GROUND, &mut stance_portable)
            }),
        ),
        (
            "forward_dynamics_derivatives",
            Box::new(|q, qd, f| Generated.forward_dynamics_derivatives(q, qd, f, f, &FLAT_GROUND, &mut fd)),
        ),
    ];
    for (name, mut call) in calls {
        let n = count_allocations(|| {
            for (q, qd, f) in &states {
                call(q, qd, f);
            }
        });
        assert_eq!(n, 0, "{name} allocated {n} times over {} calls", states.len());
    }
}
