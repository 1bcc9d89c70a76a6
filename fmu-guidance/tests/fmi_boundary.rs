//! AuvGuidance through its exported `extern "C"` functions: the shared FMI
//! boundary checks (this test build enables `fault-injection`), the FMU
//! against the library model, and an altimeter without valid flags.

use auv_control::guidance::{Guidance, GuidanceInputs, GuidanceParams};
use auv_guidance::{GUID, vr};
use fmi2_testkit::{Host, Instance, OK, Subject, api};

static API: fmi2_testkit::Api = api!(auv_guidance);

fn rate_bounds(f: &Instance) -> Vec<(u32, f64, f64)> {
    let (_, p) = f.get_real(&[vr::rate_max]);
    vec![(vr::z_ref_dot, -p[0], p[0])]
}

fn subject() -> Subject<'static> {
    Subject {
        api: &API,
        guid: GUID,
        input: (vr::z, 20.0),
        other_input: (vr::range_down, 5.0),
        output: vr::z_ref,
        fixed_parameter: (vr::altitude_ref, 4.0),
        variables: auv_guidance::variables::VARIABLES,
        output_bounds: Some(rate_bounds),
    }
}

fmi2_testkit::conformance_tests!(subject());

/// Ranges of a level vehicle at depth `z` over a flat seabed at 25 m.
fn flat(z: f64) -> (f64, f64) {
    let w = GuidanceParams::DEFAULT.beams[1].half_width;
    (
        25.0 - z,
        (25.0 - z) / (std::f64::consts::FRAC_PI_4 - w).cos(),
    )
}

fn set_inputs(f: &Instance, inp: &GuidanceInputs) {
    let reals = [inp.down.0, inp.forward.0, inp.z, inp.theta, inp.u];
    let vrs = [vr::range_down, vr::range_forward, vr::z, vr::theta, vr::u];
    assert_eq!(f.set_real(&vrs, &reals), OK);
    let flags = [i32::from(inp.down.1), i32::from(inp.forward.1)];
    assert_eq!(
        f.set_boolean(&[vr::valid_down, vr::valid_forward], &flags),
        OK
    );
}

#[test]
fn guidance_matches_the_library_bit_for_bit() {
    let host = Host::new();
    let f = Instance::new(&API, &host, "guidance", GUID);
    f.initialize();
    let mut reference = Guidance::new(GuidanceParams::DEFAULT, 0.0).unwrap();
    let mut z = 0.0;
    for k in 0..6000 {
        let (d, fw) = flat(z);
        let inp = GuidanceInputs {
            down: (d, k % 37 != 0),
            forward: (fw, true),
            z,
            theta: 0.0,
            u: 2.0,
        };
        set_inputs(&f, &inp);
        assert_eq!(f.do_step(f64::from(k) * 0.01, 0.01), OK, "{}", host.dump());
        reference.step(0.01, &inp);
        let o = reference.output();
        let (_, got) = f.get_real(&[
            vr::z_ref,
            vr::z_ref_dot,
            vr::z_ref_ddot,
            vr::seabed_depth_hat,
        ]);
        assert_eq!(
            got,
            vec![o.z_ref, o.z_ref_dot, o.z_ref_ddot, o.seabed_depth]
        );
        assert_eq!(f.get_integer(&[vr::mode]).1[0], reference.mode() as i32);
        z = o.z_ref;
    }
    assert!((z - 20.0).abs() < 0.01, "settled at 5 m altitude: {z}");
}

/// An altimeter without valid flags (left true) that reports 0, or its
/// maximum range, when it has no echo: those ranges are no echo, the
/// follower holds and then climbs, exactly as with the flags.
#[test]
fn an_altimeter_without_flags_is_understood_by_its_no_echo_value() {
    for no_echo in [0.0, 50.0] {
        let host = Host::new();
        let f = Instance::new(&API, &host, "no-flags", GUID);
        f.initialize();
        let mut t = 0.0;
        let mut step = |inp: &GuidanceInputs| {
            set_inputs(&f, inp);
            assert_eq!(f.do_step(t, 0.01), OK);
            t += 0.01;
        };
        let (d, fw) = flat(20.0);
        for _ in 0..200 {
            step(&GuidanceInputs {
                down: (d, true),
                forward: (fw, true),
                z: 20.0,
                theta: 0.0,
                u: 2.0,
            });
        }
        assert_eq!(f.get_integer(&[vr::mode]).1[0], 0);
        let lost = GuidanceInputs {
            down: (no_echo, true),
            forward: (no_echo, true),
            z: 20.0,
            theta: 0.0,
            u: 2.0,
        };
        for _ in 0..500 {
            step(&lost);
        }
        assert_eq!(f.get_integer(&[vr::mode]).1[0], 1, "holding");
        for _ in 0..600 {
            step(&lost);
        }
        assert_eq!(f.get_integer(&[vr::mode]).1[0], 2, "climbing");
    }
}

/// Every parameter lands in its own field of the model (docs/robustness.md).
#[test]
fn every_parameter_reaches_its_own_field() {
    let findings = fmi2_testkit::mapping::parameter_mapping::<auv_guidance::GuidanceFmu>(&[], &[]);
    assert!(findings.is_empty(), "{findings:#?}");
}
