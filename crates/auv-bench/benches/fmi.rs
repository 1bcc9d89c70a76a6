//! Native against C ABI, measured in the same run (docs/performance.md): one plant
//! right-hand side, one 10 ms plant step, one controller step, and the
//! closed loop of 100 s at 100 Hz; natively on the libraries and through
//! the packaged FMUs loaded with dlopen (as a compiled master does, every
//! value through fmi2SetReal/fmi2GetReal). Ends with a table of the ratios
//! next to the targets. Run: `cargo xtask package && cargo bench -p auv-bench`.

use std::hint::black_box;
use std::time::Duration;

use auv_bench::{
    FmuLoop, H, Loaded, PLANT_STEP_INPUTS, PLANT_STEP_STATE, native_closed_loop, native_controller,
    native_controller_replay, plant_step_instance, recorded_measurements,
};
use auv_dynamics::{Integrator, Vehicle, VehicleParams};
use criterion::{BatchSize, Criterion};
use fmi2_testkit::{Host, OK};

fn median_ns(id: &str) -> f64 {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/criterion")
        .join(id)
        .join("new/estimates.json");
    let text = std::fs::read_to_string(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
    v["median"]["point_estimate"].as_f64().unwrap_or(f64::NAN)
}

fn main() {
    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    let work = std::env::temp_dir().join(format!("auv-bench-{}", std::process::id()));
    let loaded = Loaded::open(&work).unwrap_or_else(|e| panic!("{e} (run `cargo xtask package`)"));

    // ---- native ------------------------------------------------------------
    let vehicle = Vehicle::new(VehicleParams::REMUS).unwrap_or_else(|e| panic!("{e}"));
    let integrator = Integrator::default();
    let (state, inputs) = (PLANT_STEP_STATE, PLANT_STEP_INPUTS);
    c.bench_function("native plant rhs", |b| {
        b.iter(|| vehicle.derivatives(black_box(&state), black_box(&inputs)))
    });
    // Advancing, as fmi2DoStep does (sin and cos cost depends on theta).
    let mut stepped = state;
    c.bench_function("native plant step 10 ms", |b| {
        b.iter(|| {
            stepped = integrator
                .step(&vehicle, black_box(&stepped), black_box(&inputs), H)
                .unwrap_or(state);
        })
    });
    // The controller alone, on the measurements it gets in the closed loop
    // (recorded from the native loop; 10,000 steps per iteration, from its
    // initial state each time).
    let record = recorded_measurements(10_000);
    let controller = native_controller();
    {
        let mut g = c.benchmark_group("controller 10,000 steps");
        g.sample_size(20);
        g.bench_function("native", |b| {
            b.iter_batched(
                || controller.clone(),
                |mut c| native_controller_replay(&mut c, &record),
                BatchSize::LargeInput,
            )
        });
        let fmu = FmuLoop::new(&loaded);
        let (status, mut initial) = fmu.controller.get_state();
        assert_eq!(status, OK);
        g.bench_function("C ABI", |b| {
            b.iter_batched(
                || assert_eq!(fmu.controller.set_state(initial), OK),
                |()| fmu.controller_replay(&record),
                BatchSize::LargeInput,
            )
        });
        assert_eq!(fmu.controller.free_state(&mut initial), OK);
        g.finish();
    }
    let mut g = c.benchmark_group("closed loop 100 s");
    g.sample_size(10);
    g.bench_function("native", |b| b.iter(|| native_closed_loop(10_000)));

    // ---- through the C ABI of the packaged FMUs -----------------------------
    g.bench_function("C ABI", |b| {
        b.iter(|| {
            let mut fmu = FmuLoop::new(&loaded);
            for _ in 0..10_000 {
                fmu.step();
            }
            fmu.z()
        })
    });
    g.finish();
    // The single plant step through the C ABI starts from the native
    // benchmark's state and inputs (sin/cos cost depends on the state).
    let callbacks = Host::silent_callbacks();
    let p = plant_step_instance(&loaded.plant, "bench-plant-step", &callbacks);
    let mut tp = 0.0;
    c.bench_function("C ABI plant fmi2DoStep 10 ms", |b| {
        b.iter(|| {
            let s = p.do_step(black_box(tp), H);
            tp += H;
            s
        })
    });
    drop(p);
    c.final_summary();

    let ns = |id: &str| median_ns(id);
    let rows = [
        (
            "plant right-hand side",
            ns("native plant rhs"),
            f64::NAN,
            "",
        ),
        (
            "plant step 10 ms",
            ns("native plant step 10 ms"),
            ns("C ABI plant fmi2DoStep 10 ms"),
            "doStep <= 2 us; overhead <= 10 %",
        ),
        (
            "controller step (closed-loop measurements; C ABI: set u, z, doStep, get F_P, delta)",
            ns("controller 10,000 steps/native") / 1e4,
            ns("controller 10,000 steps/C ABI") / 1e4,
            "overhead <= 10 %",
        ),
        (
            "closed loop 100 s at 100 Hz",
            ns("closed loop 100 s/native"),
            ns("closed loop 100 s/C ABI"),
            "overhead <= 10 %",
        ),
    ];
    println!("\n| workload | native | C ABI | C ABI / native | target |");
    println!("|---|---|---|---|---|");
    let fmt = |x: f64| {
        if x.is_nan() {
            "-".to_owned()
        } else if x >= 1e6 {
            format!("{:.2} ms", x / 1e6)
        } else if x >= 1e3 {
            format!("{:.3} us", x / 1e3)
        } else {
            format!("{x:.1} ns")
        }
    };
    for (name, native, abi, target) in rows {
        let ratio = if abi.is_nan() {
            "-".to_owned()
        } else {
            format!("{:.3}", abi / native)
        };
        println!(
            "| {name} | {} | {} | {ratio} | {target} |",
            fmt(native),
            fmt(abi)
        );
    }
    let loop_ns = ns("closed loop 100 s/C ABI");
    println!(
        "\nclosed loop through the C ABI: real-time factor {:.0} (100 s simulated in {})",
        100e9 / loop_ns,
        fmt(loop_ns)
    );
    drop(loaded);
    let _ = std::fs::remove_dir_all(work);
}
