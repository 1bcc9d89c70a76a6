//! Cost of one 10 ms `fmi2DoStep` of AuvPlant through the exported C
//! functions (guard, state machine, value store and two RK4 substeps), next to
//! the same step called natively on `auv-dynamics`. Run with
//! `cargo bench -p fmu-plant`.

use std::hint::black_box;

use auv_dynamics::{Inputs, Integrator, State, Vehicle, VehicleParams};
use auv_plant::{GUID, vr};
use criterion::{Criterion, criterion_group, criterion_main};
use fmi2_testkit::{Host, Instance, OK, api, sys};

fn bench(c: &mut Criterion) {
    let api = api!(auv_plant);
    let callbacks = Host::silent_callbacks();
    let fmu = match Instance::instantiate_with(
        &api,
        Some("bench"),
        sys::fmi2Type_fmi2CoSimulation,
        Some(GUID),
        None,
        Some(&callbacks),
        false,
    ) {
        Some(f) => f,
        None => panic!("instantiate failed"),
    };
    fmu.initialize();
    assert_eq!(fmu.set_real(&[vr::F_P, vr::delta], &[0.03, -0.1]), OK);
    let h = 0.01;
    let mut t = 0.0;
    c.bench_function("AuvPlant fmi2DoStep 10 ms (C ABI)", |b| {
        b.iter(|| {
            let s = fmu.do_step(black_box(t), h);
            t += h;
            s
        })
    });
    let vehicle = Vehicle::new(VehicleParams::REMUS).unwrap_or_else(|e| panic!("{e}"));
    let integrator = Integrator::default();
    let state = State {
        u: 1.0,
        ..State::default()
    };
    let inputs = Inputs {
        f_p: 0.03,
        delta: -0.1,
        ..Inputs::default()
    };
    c.bench_function("AuvPlant step 10 ms (native)", |b| {
        b.iter(|| integrator.step(&vehicle, black_box(&state), black_box(&inputs), h))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
