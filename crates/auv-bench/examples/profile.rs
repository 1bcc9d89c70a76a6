//! One workload of the benchmarks in a loop, for callgrind: instruction
//! counts are stable on a shared machine where times are not. Used by
//! `scripts/profile.sh`, which runs each workload at two step counts and
//! prints the instructions per step (the difference, so that loading and
//! instantiation cancel).
//!
//! `profile <native-plant|abi-plant|native-controller|abi-controller|native-controller-defaults|native-controller-ahrs|native-controller-init|abi-controller-defaults|native-loop|abi-loop|native-sonar|native-guidance> STEPS`

use std::hint::black_box;

use auv_bench::{
    FmuLoop, H, Loaded, PLANT_STEP_INPUTS, PLANT_STEP_STATE, native_closed_loop, native_controller,
    native_controller_replay, native_controller_with, plant_step_instance, recorded_measurements,
};
use auv_control::ControllerParams;
use auv_control::guidance::{Guidance, GuidanceInputs, GuidanceParams};
use auv_devices::seabed::Profile;
use auv_devices::sonar::{Pose, Sonar, SonarParams};
use auv_dynamics::{Integrator, Vehicle, VehicleParams};
use fmi2_testkit::{Host, OK};

/// The controller workloads replay the first STEPS of this many recorded
/// closed-loop steps (recorded in full whatever STEPS, so that the
/// recording cancels in the difference).
const RECORDED: usize = 10_000;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(what), Some(steps)) = (
        args.get(1),
        args.get(2).and_then(|s| s.parse::<usize>().ok()),
    ) else {
        eprintln!(
            "usage: profile <native-plant|abi-plant|native-controller|abi-controller|native-controller-defaults|native-controller-ahrs|native-controller-init|abi-controller-defaults|native-loop|abi-loop|native-sonar|native-guidance> STEPS"
        );
        std::process::exit(2);
    };
    let work = std::env::temp_dir().join(format!("auv-profile-{}", std::process::id()));
    let result = match what.as_str() {
        "native-plant" => {
            let vehicle = Vehicle::new(VehicleParams::REMUS).unwrap_or_else(|e| panic!("{e}"));
            let integrator = Integrator::default();
            let (mut s, inputs) = (PLANT_STEP_STATE, PLANT_STEP_INPUTS);
            for _ in 0..steps {
                s = integrator
                    .step(&vehicle, black_box(&s), black_box(&inputs), H)
                    .unwrap_or_else(|e| panic!("{e}"));
            }
            s.z
        }
        "native-controller" => {
            let record = recorded_measurements(RECORDED);
            native_controller_replay(&mut native_controller(), &record[..steps.min(RECORDED)])
        }
        "native-controller-defaults" => {
            let record = recorded_measurements(RECORDED);
            let mut c = native_controller_with(ControllerParams::DEFAULT);
            native_controller_replay(&mut c, &record[..steps.min(RECORDED)])
        }
        "native-controller-ahrs" => {
            let record = recorded_measurements(RECORDED);
            let mut p = ControllerParams::DEFAULT;
            p.estimator.attitude = true;
            let mut c = native_controller_with(p);
            native_controller_replay(&mut c, &record[..steps.min(RECORDED)])
        }
        "native-controller-init" => {
            // STEPS constructions at the defaults (instantiation's work:
            // the design, the stationary resolution's 30 s recursion).
            (0..steps)
                .map(|_| {
                    let c = native_controller_with(black_box(ControllerParams::DEFAULT));
                    c.funnel_shapes().0.gamma_inf
                })
                .sum()
        }
        "native-loop" => native_closed_loop(steps),
        "native-sonar" => native_sonar(steps),
        "native-guidance" => native_guidance(steps),
        "abi-plant" | "abi-controller" | "abi-controller-defaults" | "abi-loop" => {
            // `AUV_DIST`: another folder of packaged FMUs (e.g. built with line
            // tables for `callgrind_annotate`), default the workspace's dist/.
            let dist = std::env::var_os("AUV_DIST").map_or_else(auv_bench::dist, Into::into);
            let loaded = Loaded::open_from(&dist, &work).unwrap_or_else(|e| panic!("{e}"));
            let callbacks = Host::silent_callbacks();
            let acc = match what.as_str() {
                "abi-loop" => {
                    let mut fmu = FmuLoop::new(&loaded);
                    for _ in 0..steps {
                        fmu.step();
                    }
                    fmu.z()
                }
                "abi-plant" => {
                    let p = plant_step_instance(&loaded.plant, "profile-plant", &callbacks);
                    for k in 0..steps {
                        assert_eq!(p.do_step(k as f64 * H, H), OK);
                    }
                    p.get_real(&[loaded.plant.vr("z").unwrap_or_default()]).1[0]
                }
                "abi-controller-defaults" => {
                    let record = recorded_measurements(RECORDED);
                    FmuLoop::with_controller_start(&loaded, &[])
                        .controller_replay(&record[..steps.min(RECORDED)])
                }
                _ => {
                    let record = recorded_measurements(RECORDED);
                    FmuLoop::new(&loaded).controller_replay(&record[..steps.min(RECORDED)])
                }
            };
            drop(loaded);
            acc
        }
        other => {
            eprintln!("unknown workload {other}");
            std::process::exit(2);
        }
    };
    let _ = std::fs::remove_dir_all(work);
    println!("{result}");
}

/// The default sonar (10 Hz pings, 50 ms latency, noise, dropouts) over
/// the built-in seamount (8 m high, 60 m wide), stepped at `H` along a path
/// at 2 m/s 5 m above it, pitched along its slope (the first version of
/// this workload flew level at 20 m, through the mount's top 3 m, where
/// neither beam has an echo): the sum of both beams' ranges.
fn native_sonar(steps: usize) -> f64 {
    let seabed = Profile::Seamount {
        depth: 25.0,
        x0: 30.0,
        length: 60.0,
        height: 8.0,
    };
    // 5 m above the seamount, pitched along its slope.
    let pose = |t: f64| {
        let x = 2.0 * t;
        let (d, rise) = (
            seabed.depth_at(x),
            seabed.depth_at(x - 0.05) - seabed.depth_at(x + 0.05),
        );
        Pose {
            x,
            z: d - 5.0,
            theta: (rise / 0.1).atan(),
        }
    };
    let mut sonar = Sonar::new(
        SonarParams::SURVEY_ALTIMETER,
        seabed.clone(),
        1,
        0.0,
        pose(0.0),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut acc = 0.0;
    for k in 1..=steps {
        let t = k as f64 * H;
        sonar
            .step(t, black_box(pose(t)))
            .unwrap_or_else(|e| panic!("{e}"));
        acc += sonar.readings().iter().map(|r| r.range).sum::<f64>();
        #[cfg(feature = "dearer")]
        for i in 0..100 {
            acc += black_box(i as f64);
        }
    }
    acc
}

/// The default bottom follower at `H` over a flat seabed at 25 m, both
/// beams valid, the ranges changing at 10 Hz as pings do: the sum of
/// `z_ref`.
fn native_guidance(steps: usize) -> f64 {
    let p = GuidanceParams::DEFAULT;
    let mut g = Guidance::new(p, 20.0).unwrap_or_else(|e| panic!("{e}"));
    let forward = 5.0 / (std::f64::consts::FRAC_PI_4 - p.beams[1].half_width).cos();
    let mut acc = 0.0;
    for k in 0..steps {
        let ping = (k / 10) as f64;
        let wobble = 0.01 * (0.7 * ping).sin();
        let inp = GuidanceInputs {
            down: (5.0 + wobble, true),
            forward: (forward - wobble, true),
            z: 20.0,
            theta: 0.0,
            u: 2.0,
        };
        g.step(H, black_box(&inp));
        acc += g.output().z_ref;
    }
    acc
}
