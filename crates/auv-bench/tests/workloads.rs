//! The two closed loops the benchmarks time compute the same thing: the
//! packaged FMUs through the C ABI and the libraries natively end 100 s at
//! the same depth (within the time-base difference of the controller's
//! clock), and both at the paper's 20 m.

use auv_bench::{
    FmuLoop, Loaded, native_closed_loop, native_controller, native_controller_replay,
    recorded_measurements,
};

#[test]
fn fmu_and_native_closed_loops_agree() {
    let work = std::env::temp_dir().join(format!("auv-bench-test-{}", std::process::id()));
    let loaded = match Loaded::open(&work) {
        Ok(l) => l,
        Err(e) => panic!("{e} (run `cargo xtask package` first)"),
    };
    let mut fmu = FmuLoop::new(&loaded);
    for _ in 0..10_000 {
        fmu.step();
    }
    let native = native_closed_loop(10_000);
    let via_fmi = fmu.z();
    println!("100 s: native z = {native}, through the C ABI z = {via_fmi}");
    assert!((native - via_fmi).abs() < 1e-6, "{native} vs {via_fmi}");
    assert!((native - 20.0).abs() < 0.005);

    // The controller alone on the recorded measurements: the same commands
    // natively and through the C ABI (restored to its initial state, twice).
    let record = recorded_measurements(10_000);
    let native = native_controller_replay(&mut native_controller(), &record);
    let fresh = FmuLoop::new(&loaded);
    let (status, mut initial) = fresh.controller.get_state();
    assert_eq!(status, fmi2_testkit::OK);
    for _ in 0..2 {
        assert_eq!(fresh.controller.set_state(initial), fmi2_testkit::OK);
        let via_fmi = fresh.controller_replay(&record);
        println!("replay: sum of delta native {native}, through the C ABI {via_fmi}");
        assert!(
            (native - via_fmi).abs() <= 1e-9 * native.abs(),
            "{native} vs {via_fmi}"
        );
    }
    assert_eq!(fresh.controller.free_state(&mut initial), fmi2_testkit::OK);
    drop(fresh);
    drop(fmu);
    drop(loaded);
    let _ = std::fs::remove_dir_all(work);
}
