//! AuvDepthSensor through its exported `extern "C"` functions: the shared
//! FMI boundary checks (this test build enables `fault-injection`) and the
//! sensor against the library channels.

use auv_depth_sensor::{GUID, STREAM_U, STREAM_Z, vr};
use auv_devices::sensor::{Channel, ChannelParams};
use fmi2_testkit::{Host, Instance, OK, Subject, api};

static API: fmi2_testkit::Api = api!(auv_depth_sensor);

fn subject() -> Subject<'static> {
    Subject {
        api: &API,
        guid: GUID,
        input: (vr::z_true, 12.0),
        other_input: (vr::u_true, 1.5),
        output: vr::z_meas,
        fixed_parameter: (vr::sigma_z, 0.05),
        variables: auv_depth_sensor::variables::VARIABLES,
        output_bounds: None,
    }
}

fmi2_testkit::conformance_tests!(subject());

#[test]
fn sensor_matches_the_library_bit_for_bit() {
    let host = Host::new();
    let f = Instance::new(&API, &host, "sensor", GUID);
    assert_eq!(f.set_real(&[vr::z_true, vr::u_true], &[0.0, 1.0]), OK);
    f.initialize();
    let mut z = Channel::new(ChannelParams::PRESSURE_DEPTH, 1, STREAM_Z, 0.0, 0.0);
    let mut u = Channel::new(ChannelParams::DVL_SPEED, 1, STREAM_U, 0.0, 1.0);
    assert_eq!(
        f.get_real(&[vr::z_meas, vr::u_meas]).1,
        vec![z.output(), u.output()]
    );
    let mut t = 0.0;
    for k in 0..3000 {
        let (zt, ut) = (
            20.0 * (0.01 * f64::from(k)).sin(),
            1.0 + 0.001 * f64::from(k),
        );
        assert_eq!(f.set_real(&[vr::z_true, vr::u_true], &[zt, ut]), OK);
        assert_eq!(f.do_step(t, 0.01), OK, "{}", host.dump());
        t += 0.01;
        z.step(t, zt).expect("z");
        u.step(t, ut).expect("u");
        assert_eq!(
            f.get_real(&[vr::z_meas, vr::u_meas]).1,
            vec![z.output(), u.output()],
            "{k}"
        );
    }
}

/// `ideal` and all-zero settings both pass the inputs through bit for bit.
#[test]
fn ideal_and_zero_settings_pass_the_inputs_through() {
    let host = Host::new();
    let ideal = Instance::new(&API, &host, "ideal", GUID);
    assert_eq!(ideal.set_boolean(&[vr::ideal], &[1]), OK);
    let zero = Instance::new(&API, &host, "zero", GUID);
    let settings = [
        vr::sigma_z,
        vr::resolution_z,
        vr::rate_z,
        vr::latency_z,
        vr::sigma_u,
        vr::resolution_u,
        vr::rate_u,
        vr::latency_u,
    ];
    assert_eq!(zero.set_real(&settings, &[0.0; 8]), OK);
    for f in [&ideal, &zero] {
        f.initialize();
    }
    for k in 0..500 {
        let (zt, ut) = (
            (0.37 * f64::from(k)).sin() * 20.0,
            (0.11 * f64::from(k)).cos(),
        );
        for f in [&ideal, &zero] {
            assert_eq!(f.set_real(&[vr::z_true, vr::u_true], &[zt, ut]), OK);
            assert_eq!(f.do_step(f64::from(k) * 0.01, 0.01), OK);
            let (_, got) = f.get_real(&[vr::z_meas, vr::u_meas]);
            assert_eq!(
                [got[0].to_bits(), got[1].to_bits()],
                [zt.to_bits(), ut.to_bits()]
            );
        }
    }
}

/// The same seed gives the same measurements at 10 ms and 50 ms steps; a
/// different seed gives different ones.
#[test]
fn noise_is_reproducible_across_step_sizes_and_seeds() {
    let host = Host::new();
    let run = |h: f64, seed: i32| {
        let f = Instance::new(&API, &host, "seeded", GUID);
        assert_eq!(f.set_integer(&[vr::seed], &[seed]), OK);
        assert_eq!(f.set_real(&[vr::z_true], &[5.0]), OK);
        f.initialize();
        let mut out = Vec::new();
        let n = (10.0 / h).round() as usize;
        for k in 0..n {
            assert_eq!(f.do_step(k as f64 * h, h), OK);
            // Every 0.1 s (the depth sample period): the held sample.
            if ((k + 1) as f64 * h * 10.0 - ((k + 1) as f64 * h * 10.0).round()).abs() < 1e-9 {
                out.push(f.get_real(&[vr::z_meas]).1[0]);
            }
        }
        out
    };
    let a = run(0.01, 7);
    assert_eq!(a.len(), 100);
    assert_eq!(a, run(0.05, 7));
    assert_ne!(a, run(0.01, 8));
    assert!(a.iter().any(|z| (z - 5.0).abs() > 0.005), "noise present");
}

/// Every input and parameter lands in its own field of the model (issue
/// #13): a swapped or dropped mapping in the reader fails here.
#[test]
fn every_parameter_reaches_its_own_field() {
    let findings =
        fmi2_testkit::mapping::parameter_mapping::<auv_depth_sensor::SensorFmu>(&[], &[]);
    assert!(findings.is_empty(), "{findings:#?}");
}
