//! The two closed loops the benchmarks time compute the same thing: the
//! packaged FMUs through the C ABI and the libraries natively end 100 s at
//! the same depth (within the time-base difference of the controller's
//! clock), and both at the paper's 20 m.

use auv_bench::{FmuLoop, Loaded, native_closed_loop};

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
    drop(fmu);
    drop(loaded);
    let _ = std::fs::remove_dir_all(work);
}
