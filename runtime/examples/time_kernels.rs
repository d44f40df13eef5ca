use pushrec_codegen::{KernelOutputs, Kernels};
fn main() {
    let robot = pushrec::robot::built_robot().unwrap();
    let generic = pushrec_codegen::reference::GenericKernels::new(&robot);
    let mut states = Vec::new();
    let mut s = 1u64;
    for _ in 0..64 {
        let mut q = robot.stance_q([0.0, 0.0, 0.4, 0.0, 0.0, 0.0]);
        let mut qd = [0.0; 18];
        for i in 0..18 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            q[i] += (s % 1000) as f64 * 1e-4;
            qd[i] = (s % 777) as f64 * 1e-3;
        }
        states.push((q, qd));
    }
    let mut out = Box::<KernelOutputs>::default();
    let time = |f: &mut dyn FnMut(usize)| {
        let n = 20000;
        let t = std::time::Instant::now();
        for i in 0..n {
            f(i % 64)
        }
        t.elapsed().as_nanos() as f64 / n as f64
    };
    for name in ["all", "mass_matrix", "coriolis", "edge_rows", "stance_map", "foot_jacobian"] {
        let g = time(&mut |i| {
            let (q, qd) = &states[i];
            match name {
                "all" => pushrec_generated::Generated.all(q, qd, &mut out),
                "mass_matrix" => pushrec_generated::Generated.mass_matrix(q, &mut out.mass_matrix),
                "coriolis" => pushrec_generated::Generated.coriolis(q, qd, &mut out.coriolis),
                "edge_rows" => {
                    pushrec_generated::Generated.edge_rows(q, qd, &mut out.edge_gain, &mut out.edge_offset)
                }
                "stance_map" => pushrec_generated::Generated.stance_map(
                    q,
                    qd,
                    &mut out.stance_map,
                    &mut out.stance_offset,
                ),
                _ => pushrec_generated::Generated.foot_jacobian(q, &mut out.foot_jacobian),
            };
            std::hint::black_box(&out);
        });
        println!("{name}: generated {g:.0} ns");
    }
    let sep = time(&mut |i| {
        let (q, qd) = &states[i];
        separate(q, qd, &mut out);
        std::hint::black_box(&out);
    });
    println!("separate kernels in sequence: {sep:.0} ns");
    let r = time(&mut |i| {
        let (q, qd) = &states[i];
        generic.all(q, qd, &mut out);
        std::hint::black_box(&out);
    });
    println!("all generic: {r:.0} ns");
}
#[allow(dead_code)]
fn separate(q: &[f64; 18], qd: &[f64; 18], out: &mut KernelOutputs) {
    use pushrec_generated::kernels as k;
    k::mass_matrix(q, &mut out.mass_matrix);
    k::coriolis(q, qd, &mut out.coriolis);
    k::gravity(q, &mut out.gravity);
    k::feet(q, &mut out.feet);
    k::foot_jacobian(q, &mut out.foot_jacobian);
    k::foot_bias(q, qd, &mut out.foot_bias);
    k::stance_map(q, qd, &mut out.stance_map, &mut out.stance_offset);
    k::edge_rows(q, qd, &mut out.edge_gain, &mut out.edge_offset);
}
