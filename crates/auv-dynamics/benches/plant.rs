//! Native cost of the plant model: one right-hand side, one RK4 substep and
//! one 10 ms communication step at the default substep (two RK4 substeps).
//! Run with `cargo bench -p auv-dynamics`.

use std::hint::black_box;

use auv_dynamics::{Inputs, Integrator, State, Vehicle, VehicleParams, rk4};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let vehicle = match Vehicle::new(VehicleParams::REMUS) {
        Ok(v) => v,
        Err(e) => panic!("Table 1 parameters rejected: {e}"),
    };
    let state = State {
        u: 2.0,
        w: -0.06,
        q: 0.01,
        theta: -0.03,
        z: 5.0,
        x: 10.0,
    };
    let inputs = Inputs {
        f_p: 2.0,
        delta: -0.1,
        z_h: 0.3,
        m_p: 0.2,
    };
    let integrator = Integrator::default();
    c.bench_function("plant rhs", |b| {
        b.iter(|| vehicle.derivatives(black_box(&state), black_box(&inputs)))
    });
    c.bench_function("plant rk4 substep", |b| {
        b.iter(|| rk4(&vehicle, black_box(&state), black_box(&inputs), 0.005))
    });
    c.bench_function("plant step 10 ms", |b| {
        b.iter(|| integrator.step(&vehicle, black_box(&state), black_box(&inputs), 0.01))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
