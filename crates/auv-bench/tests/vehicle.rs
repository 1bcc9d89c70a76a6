//! The controller's defaults on the native four-FMU vehicle
//! (`auv_bench::vehicle`: the libraries stepped exactly as the fmpy runner
//! steps the FMUs): the targets of docs/controller.md §13, checked in milliseconds here
//! and through the packaged FMUs in `tests/test_vehicle_system.py`.

use auv_bench::vehicle::{Metrics, metrics, named_case, simulate};

fn runs(case: &str, seeds: std::ops::RangeInclusive<u64>) -> Vec<Metrics> {
    seeds
        .map(|seed| {
            let tr = simulate(&named_case(case, seed));
            assert!(tr.failed.is_none(), "{case} seed {seed}: {:?}", tr.failed);
            metrics(&tr, 20.0, 2.0)
        })
        .collect()
}

fn mean(ms: &[Metrics], f: impl Fn(&Metrics) -> f64) -> f64 {
    ms.iter().map(f).sum::<f64>() / ms.len() as f64
}

fn summary(case: &str, ms: &[Metrics]) -> [f64; 4] {
    let s = [
        mean(ms, |m| m.last_10s),
        mean(ms, |m| m.rms_60_90),
        mean(ms, |m| m.fin_std.to_degrees()),
        mean(ms, |m| m.fin_increments.to_degrees()),
    ];
    println!(
        "{case}: last 10 s {:.2} cm, RMS 60-90 s {:.2} cm, fin std {:.2} deg, increments {:.3} deg, \
         breaches {:?}",
        100.0 * s[0],
        100.0 * s[1],
        s[2],
        s[3],
        ms.iter().map(|m| m.breaches).collect::<Vec<_>>()
    );
    s
}

#[test]
fn depth_only_with_the_default_sensor_meets_issue_11() {
    let ms = runs("nominal", 1..=10);
    let [last, rms, fin_std, inc] = summary("depth only", &ms);
    assert!(last <= 0.04 && rms <= 0.02 && fin_std <= 4.0 && inc <= 0.4);
    assert!(ms.iter().all(|m| m.breaches == 0));
}

#[test]
fn with_the_ahrs_meets_issue_11() {
    let ms = runs("ahrs", 1..=10);
    let [last, rms, fin_std, _] = summary("AHRS", &ms);
    assert!(last <= 0.006 && rms <= 0.0033 && fin_std <= 0.5);
    assert!(ms.iter().all(|m| m.breaches == 0));
}

#[test]
fn plant_model_errors_with_realistic_sensors() {
    for plant in ["hydro-0.8", "hydro-1.2", "all-0.8", "all-1.2"] {
        let depth = runs(plant, 1..=5);
        let [last, ..] = summary(plant, &depth);
        assert!(last <= 0.06, "{plant}");
        assert!(depth.iter().all(|m| m.breaches == 0), "{plant}");
        let case = format!("{plant}+ahrs");
        let ahrs = runs(&case, 1..=5);
        let [last, ..] = summary(&case, &ahrs);
        assert!(last <= 0.01, "{case}");
        assert!(ahrs.iter().all(|m| m.breaches == 0), "{case}");
    }
}

#[test]
fn ideal_sensors_keep_the_papers_results() {
    for plant in [
        "ideal+calm",
        "ideal",
        "ideal+hydro-0.8",
        "ideal+hydro-1.2",
        "ideal+all-0.8",
        "ideal+all-1.2",
    ] {
        let m = runs(plant, 1..=1)[0];
        println!(
            "{plant}: settle {} s, last 10 s {} m, breaches {}",
            m.settle_2pct, m.last_10s, m.breaches
        );
        assert!(
            m.settle_2pct <= 30.0 && m.last_10s <= 0.016 && m.breaches == 0,
            "{plant}"
        );
    }
}
