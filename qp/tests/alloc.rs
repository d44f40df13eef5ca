//! Heap allocations per solve, counted by a wrapping global allocator.
//!
//! The allocator lives in this test binary only. Counting is per thread (the
//! test harness runs tests on several threads), switched on around the code
//! being measured.

mod common;

use common::{feasible, Rng};
use pushrec_qp::{ClarabelQp, DenseQp, QpProblem, QpSolver, QpStatus};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
}

fn record(size: usize) {
    // `try_with` so that allocations during thread teardown are harmless.
    let _ = ARMED.try_with(|armed| {
        if armed.get() {
            COUNT.with(|c| c.set(c.get() + 1));
            BYTES.with(|b| b.set(b.get() + size as u64));
        }
    });
}

// SAFETY: forwards every call unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` with counting on; returns (allocations, bytes).
fn counted(f: impl FnOnce()) -> (u64, u64) {
    COUNT.with(|c| c.set(0));
    BYTES.with(|b| b.set(0));
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    (COUNT.with(Cell::get), BYTES.with(Cell::get))
}

fn problems<const N: usize, const M: usize>(seed: u64, n_eq: usize, n: usize) -> Vec<QpProblem<N, M>> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| feasible(&mut rng, n_eq)).collect()
}

/// Solves every problem `rounds` times; returns (allocations, bytes, solves).
fn measure<const N: usize, const M: usize>(
    solver: &mut impl QpSolver<N, M>,
    ps: &[QpProblem<N, M>],
    rounds: usize,
) -> (u64, u64, u64) {
    let mut x = [0.0; N];
    assert_eq!(solver.solve(&ps[0], &mut x).status, QpStatus::Solved); // setup
    let mut solved = 0u64;
    let (count, bytes) = counted(|| {
        for _ in 0..rounds {
            for p in ps {
                solved += u64::from(solver.solve(p, &mut x).status == QpStatus::Solved);
            }
        }
    });
    assert_eq!(solved, (rounds * ps.len()) as u64);
    (count, bytes, solved)
}

#[test]
fn counter_sees_allocations() {
    let (count, bytes) = counted(|| drop(std::hint::black_box(vec![1u8; 100])));
    assert_eq!((count, bytes), (1, 100));
}

#[test]
fn dense_solve_does_not_allocate() {
    let ps = problems::<6, 48>(31, 0, 500);
    let (count, _, solves) = measure(&mut DenseQp::<6, 48>::default(), &ps, 20);
    println!("DenseQp 6x48: {count} allocations in {solves} solves");
    assert_eq!(count, 0);

    let ps = problems::<18, 54>(32, 6, 200);
    let mut solver = Box::new(DenseQp::<18, 54>::default());
    let (count, _, solves) = measure(solver.as_mut(), &ps, 20);
    println!("DenseQp 18x54: {count} allocations in {solves} solves");
    assert_eq!(count, 0);
}

#[test]
fn dense_failure_paths_do_not_allocate() {
    let mut p = problems::<6, 48>(33, 0, 1).remove(0);
    let mut solver = DenseQp::<6, 48>::default();
    let mut x = [0.0; 6];
    let (count, _) = counted(|| {
        p.linear[0] = f64::NAN;
        assert_eq!(solver.solve(&p, &mut x).status, QpStatus::NumericalError);
        p.linear[0] = 0.0;
        p.rows[1] = p.rows[0].map(|v| -v);
        p.bounds[1] = -p.bounds[0] + 1.0;
        assert_eq!(solver.solve(&p, &mut x).status, QpStatus::Infeasible);
    });
    assert_eq!(count, 0);
}

#[test]
fn clarabel_allocations_per_solve() {
    let ps = problems::<6, 48>(34, 0, 200);
    let (count, bytes, solves) = measure(&mut ClarabelQp::<6, 48>::default(), &ps, 1);
    println!(
        "ClarabelQp 6x48: {:.1} allocations, {:.0} bytes per solve (after setup)",
        count as f64 / solves as f64,
        bytes as f64 / solves as f64
    );
    let ps = problems::<18, 54>(35, 6, 100);
    let (count, bytes, solves) = measure(&mut ClarabelQp::<18, 54>::default(), &ps, 1);
    println!(
        "ClarabelQp 18x54: {:.1} allocations, {:.0} bytes per solve (after setup)",
        count as f64 / solves as f64,
        bytes as f64 / solves as f64
    );
}
