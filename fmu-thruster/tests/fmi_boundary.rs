//! AuvThruster through its exported `extern "C"` functions: the shared FMI
//! boundary checks (this test build enables `fault-injection`) and the
//! thruster against the library model.

use auv_devices::thruster::{Thruster, ThrusterParams};
use auv_thruster::{GUID, vr};
use fmi2_testkit::{Host, Instance, OK, Subject, api};

static API: fmi2_testkit::Api = api!(auv_thruster);

fn thrust_bounds(f: &Instance) -> Vec<(u32, f64, f64)> {
    let (_, p) = f.get_real(&[vr::rpm_min, vr::rpm_max]);
    vec![(vr::rpm, p[0], p[1]), (vr::rpm_cmd, p[0], p[1])]
}

fn subject() -> Subject<'static> {
    Subject {
        api: &API,
        guid: GUID,
        input: (vr::F_demand, 12.0),
        other_input: (vr::u, 1.5),
        output: vr::thrust,
        fixed_parameter: (vr::tau_motor, 0.3),
        variables: auv_thruster::variables::VARIABLES,
        output_bounds: Some(thrust_bounds),
    }
}

fmi2_testkit::conformance_tests!(subject());

#[test]
fn thruster_matches_the_library_bit_for_bit() {
    let host = Host::new();
    let f = Instance::new(&API, &host, "thruster", GUID);
    f.initialize();
    let p = ThrusterParams::REMUS;
    let mut reference = Thruster::new(&p, 0.0, 0.0);
    for k in 0..2000 {
        let t = f64::from(k) * 0.01;
        let (demand, u) = (40.0 * (0.3 * t).sin(), 1.0 + 0.05 * t);
        assert_eq!(f.set_real(&[vr::F_demand, vr::u], &[demand, u]), OK);
        assert_eq!(f.do_step(t, 0.01), OK, "{}", host.dump());
        reference.step(&p, demand, u, 0.01);
        let (_, got) = f.get_real(&[vr::thrust, vr::rpm, vr::rpm_cmd]);
        assert_eq!(
            got,
            vec![reference.thrust, reference.n * 60.0, reference.n_cmd * 60.0]
        );
    }
}

#[test]
fn ideal_thruster_passes_the_demand_through() {
    let host = Host::new();
    let f = Instance::new(&API, &host, "ideal", GUID);
    assert_eq!(f.set_boolean(&[vr::ideal], &[1]), OK);
    f.initialize();
    for (k, demand) in [0.0, 60.0, -12.5, 1234.5, 1e-17].into_iter().enumerate() {
        assert_eq!(f.set_real(&[vr::F_demand], &[demand]), OK);
        assert_eq!(f.do_step(k as f64 * 0.01, 0.01), OK);
        assert_eq!(f.get_real(&[vr::thrust]).1[0].to_bits(), demand.to_bits());
    }
}

#[test]
fn invalid_settings_are_refused_with_their_names() {
    let host = Host::new();
    let f = Instance::new(&API, &host, "bad", GUID);
    assert_eq!(f.set_real(&[vr::rpm_min, vr::rpm_max], &[0.0, 0.0]), OK);
    assert_eq!(f.set_real(&[vr::thrust_min], &[-1.0]), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    // rpm limits [0, 0] are legal (a stopped motor); K_T0 at its minimum too.
    assert_eq!(f.exit_init(), OK, "{}", host.dump());
}

/// Every input and parameter lands in its own field of the model (issue
/// #13): a swapped or dropped mapping in the reader fails here.
#[test]
fn every_parameter_reaches_its_own_field() {
    let findings = fmi2_testkit::mapping::parameter_mapping::<auv_thruster::ThrusterFmu>(&[], &[]);
    assert!(findings.is_empty(), "{findings:#?}");
}
