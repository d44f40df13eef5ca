use pushrec::scenario::{Scenario, TorqueLaw};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut s = Scenario::load(std::path::Path::new(&args[1])).unwrap();
    if let Some(law) = args.get(2) {
        s.control.torque_law = match law.as_str() {
            "paper" => TorqueLaw::Paper,
            "consistent" => TorqueLaw::Consistent,
            _ => TorqueLaw::Optimal,
        };
    }
    if let Some(d) = args.get(3) {
        s.duration = d.parse().unwrap();
    }
    let robot = pushrec::robot::built_robot().unwrap();
    let t0 = std::time::Instant::now();
    let out = pushrec::run::simulate(&s, &robot, &mut |_| {}).unwrap();
    let n = out.samples.len() as f64;
    let err = |i: usize| {
        let v: Vec<f64> = out.samples.iter().map(|x| x.q[i] - x.base_desired[i]).collect();
        ((v.iter().map(|e| e * e).sum::<f64>() / n).sqrt(), v.iter().fold(0.0f64, |a, e| a.max(e.abs())))
    };
    println!("wall {:?} ticks {} ended {:?}", t0.elapsed(), out.samples.len(), out.ended_early);
    for (name, i) in [("x", 0), ("z", 2), ("pitch", 4)] {
        let (r, m) = err(i);
        println!("{name}: rms {r:.4} max {m:.4}");
    }
    let min_m = out.samples.iter().map(|x| x.min_edge_moment()).fold(f64::INFINITY, f64::min);
    let peak_tau = out.samples.iter().flat_map(|x| x.tau.iter().map(|t| t.abs())).fold(0.0f64, f64::max);
    let fb = out.samples.iter().filter(|x| x.fallback).count();
    let maxit = out.samples.iter().map(|x| x.qp_iterations).max().unwrap();
    let mut qt: Vec<f64> = out.samples.iter().map(|x| x.qp_time_us).collect();
    qt.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("min edge {min_m:.2} peak tau {peak_tau:.2} fallbacks {fb} max iters {maxit} qp p50 {:.2}us p99 {:.2}us", qt[qt.len()/2], qt[qt.len()*99/100]);
    let last = out.samples.last().unwrap();
    println!(
        "final err x {:.4} z {:.4} pitch {:.4}",
        last.q[0] - last.base_desired[0],
        last.q[2] - last.base_desired[2],
        last.q[4] - last.base_desired[4]
    );
    for v in &out.violations {
        println!(
            "viol foot {} {:.3}-{:.3} slip {} lift {} peak {:?} minfn {:.1}",
            v.foot, v.start, v.end, v.slip, v.lift_off, v.peak_friction_ratio, v.min_normal
        );
    }
    // predicted vs true at t=0.2
    let s0 = &out.samples[200];
    println!("t=0.2 pred {:?}\n      true {:?}", s0.force_predicted_local, s0.force_true_local);
}
