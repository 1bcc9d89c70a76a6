//! AuvSonar through its exported `extern "C"` functions: the shared FMI
//! boundary checks (this test build enables `fault-injection`), the FMU
//! against the library model, the seabed files and their errors.

use auv_devices::seabed::Profile;
use auv_devices::sonar::{Pose, Sonar, SonarParams};
use auv_sonar::{GUID, vr};
use fmi2_testkit::{ERROR, Host, Instance, OK, Subject, api};

static API: fmi2_testkit::Api = api!(auv_sonar);

const RESOURCES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/resources");

fn range_bounds(f: &Instance) -> Vec<(u32, f64, f64)> {
    let (_, p) = f.get_real(&[vr::range_max]);
    vec![(vr::range_down, 0.0, p[0]), (vr::range_forward, 0.0, p[0])]
}

fn subject() -> Subject<'static> {
    Subject {
        api: &API,
        guid: GUID,
        input: (vr::x, 12.0),
        other_input: (vr::z, 20.0),
        output: vr::range_down,
        fixed_parameter: (vr::sigma, 0.03),
        variables: auv_sonar::variables::VARIABLES,
        output_bounds: Some(range_bounds),
    }
}

fmi2_testkit::conformance_tests!(subject());

/// An instance whose resources/ folder is this crate's.
fn with_resources<'a>(host: &Host, name: &str) -> Instance<'a> {
    Instance::instantiate_with(
        &API,
        Some(name),
        fmi2_testkit::sys::fmi2Type_fmi2CoSimulation,
        Some(GUID),
        Some(&format!("file://{RESOURCES}/")),
        Some(&host.callbacks()),
        true,
    )
    .expect("instantiate")
}

/// A pose along a descending, pitching path over 60 s.
fn path(t: f64) -> Pose {
    Pose {
        x: 2.0 * t,
        z: 15.0 + 0.1 * t,
        theta: 0.05 * (0.4 * t).sin(),
    }
}

fn set_pose(f: &Instance, p: &Pose) {
    assert_eq!(
        f.set_real(&[vr::x, vr::z, vr::theta], &[p.x, p.z, p.theta]),
        OK
    );
}

#[test]
fn sonar_matches_the_library_bit_for_bit() {
    let host = Host::new();
    let f = Instance::new(&API, &host, "sonar", GUID);
    let p0 = path(0.0);
    set_pose(&f, &p0);
    f.initialize();
    let mut reference = Sonar::new(
        SonarParams::SURVEY_ALTIMETER,
        Profile::Flat { depth: 25.0 },
        1,
        0.0,
        p0,
    )
    .unwrap();
    for k in 1..=6000 {
        let t = f64::from(k) * 0.01;
        let p = path(t);
        set_pose(&f, &p);
        assert_eq!(f.do_step(t - 0.01, 0.01), OK, "{}", host.dump());
        reference.step(t, p).unwrap();
        let [down, fwd] = reference.readings();
        let (_, r) = f.get_real(&[vr::range_down, vr::range_forward, vr::altitude_true]);
        let (_, b) = f.get_boolean(&[vr::valid_down, vr::valid_forward]);
        assert_eq!(
            r,
            vec![down.range, fwd.range, reference.altitude(&p).unwrap()],
            "t = {t}"
        );
        assert_eq!(r[2], 25.0 - p.z);
        assert_eq!(b, vec![i32::from(down.valid), i32::from(fwd.valid)]);
    }
}

/// The ideal sonar over a flat seabed: level, the down beam reads the
/// altitude and the 45 deg beam altitude / cos(45 deg - 3 deg).
#[test]
fn ideal_sonar_reports_the_geometry() {
    let host = Host::new();
    let f = Instance::new(&API, &host, "ideal", GUID);
    assert_eq!(f.set_boolean(&[vr::ideal], &[1]), OK);
    set_pose(
        &f,
        &Pose {
            x: 0.0,
            z: 20.0,
            theta: 0.0,
        },
    );
    f.initialize();
    for (k, z) in [20.0, 21.5, 10.0].into_iter().enumerate() {
        set_pose(
            &f,
            &Pose {
                x: 3.0 * k as f64,
                z,
                theta: 0.0,
            },
        );
        assert_eq!(f.do_step(k as f64 * 0.01, 0.01), OK);
        let (_, r) = f.get_real(&[vr::range_down, vr::range_forward]);
        let h = 25.0 - z;
        assert!((r[0] - h).abs() < 1e-12, "{r:?}");
        let want = h / (45f64 - 3.0).to_radians().cos();
        assert!((r[1] - want).abs() < 1e-12, "{r:?} vs {want}");
    }
}

/// Run `steps` steps of 10 ms along `path` and collect the outputs.
fn run(f: &Instance, host: &Host, steps: u32) -> Vec<(Vec<f64>, Vec<i32>)> {
    set_pose(f, &path(0.0));
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK, "{}", host.dump());
    (1..=steps)
        .map(|k| {
            let t = f64::from(k) * 0.01;
            set_pose(f, &path(t));
            assert_eq!(f.do_step(t - 0.01, 0.01), OK, "{}", host.dump());
            let (_, r) = f.get_real(&[vr::range_down, vr::range_forward, vr::altitude_true]);
            let (_, b) = f.get_boolean(&[vr::valid_down, vr::valid_forward]);
            (r, b)
        })
        .collect()
}

/// Real parameters and their values.
type Settings = &'static [(u32, f64)];

/// Each shipped file gives the run of the built-in profile it describes
/// (within 1e-9 m: a polyline cut at other points gives the same ranges
/// up to rounding), read relative to resources/ and by absolute path.
#[test]
fn seabed_files_match_the_built_in_profiles() {
    let cases: [(&str, i32, Settings); 4] = [
        ("flat25.csv", 0, &[]),
        (
            "ramp10.csv",
            1,
            &[(vr::seabed_x0, 50.0), (vr::seabed_length, 60.0)],
        ),
        (
            "step3.csv",
            3,
            &[(vr::seabed_x0, 80.0), (vr::seabed_height, 3.0)],
        ),
        (
            "seamount.csv",
            4,
            &[
                (vr::seabed_x0, 100.0),
                (vr::seabed_length, 60.0),
                (vr::seabed_height, 8.0),
            ],
        ),
    ];
    for (file, kind, settings) in cases {
        let host = Host::new();
        let built_in = Instance::new(&API, &host, "built-in", GUID);
        assert_eq!(built_in.set_integer(&[vr::seabed_profile], &[kind]), OK);
        for &(vr, value) in settings {
            assert_eq!(built_in.set_real(&[vr], &[value]), OK);
        }
        let a = run(&built_in, &host, 6000);
        for name in [file.to_owned(), format!("{RESOURCES}/{file}")] {
            let from_file = with_resources(&host, "file");
            assert_eq!(from_file.set_integer(&[vr::seabed_profile], &[5]), OK);
            assert_eq!(from_file.set_string(&[vr::seabed_file], &[&name]), OK);
            let b = run(&from_file, &host, 6000);
            for (k, ((ra, va), (rb, vb))) in a.iter().zip(&b).enumerate() {
                assert_eq!(va, vb, "{file} step {k}");
                for (x, y) in ra.iter().zip(rb) {
                    assert!((x - y).abs() < 1e-9, "{file} step {k}: {ra:?} vs {rb:?}");
                }
            }
        }
    }
}

/// Initialise with the seabed file `name` (profile 5); the status and the
/// host's log.
fn init_with_file(name: &str, resources: bool) -> (u32, Host) {
    let host = Host::new();
    let f = if resources {
        with_resources(&host, "bad")
    } else {
        Instance::instantiate_with(
            &API,
            Some("bad"),
            fmi2_testkit::sys::fmi2Type_fmi2CoSimulation,
            Some(GUID),
            None,
            Some(&host.callbacks()),
            true,
        )
        .expect("instantiate")
    };
    assert_eq!(f.set_integer(&[vr::seabed_profile], &[5]), OK);
    assert_eq!(f.set_string(&[vr::seabed_file], &[name]), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    let status = f.exit_init();
    (status, host)
}

#[test]
fn bad_seabed_files_are_errors_naming_file_and_line() {
    let dir = std::env::temp_dir().join(format!("auv-sonar-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "x, depth\n0, 25\n10, 24\n5, 23\n").unwrap();
    let (status, host) = init_with_file(bad.to_str().unwrap(), false);
    assert_eq!(status, ERROR);
    let want = format!(
        "seabed file '{}', line 4: x = 5 is less than",
        bad.display()
    );
    assert!(
        host.has(ERROR, &["fmi2ExitInitializationMode", &want]),
        "{}",
        host.dump()
    );
    let (status, host) = init_with_file("missing.csv", true);
    assert_eq!(status, ERROR);
    assert!(
        host.has(ERROR, &["missing.csv", "No such file"]),
        "{}",
        host.dump()
    );
    let (status, host) = init_with_file("ramp10.csv", false);
    assert_eq!(status, ERROR);
    assert!(
        host.has(ERROR, &["'ramp10.csv' is relative"]),
        "{}",
        host.dump()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_seabed_choice_is_explicit() {
    let host = Host::new();
    let f = Instance::new(&API, &host, "choice", GUID);
    assert_eq!(f.set_string(&[vr::seabed_file], &["ramp10.csv"]), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    assert!(host.has(
        ERROR,
        &["seabed_file = 'ramp10.csv' is set but seabed_profile = 0"]
    ));
    let host = Host::new();
    let f = Instance::new(&API, &host, "choice", GUID);
    assert_eq!(f.set_integer(&[vr::seabed_profile], &[5]), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    assert!(host.has(ERROR, &["seabed_profile = 5", "seabed_file is empty"]));
}

/// Every parameter lands in its own field of the model (docs/robustness.md); the
/// String `seabed_file` is checked by the file tests above.
#[test]
fn every_parameter_reaches_its_own_field() {
    let findings = fmi2_testkit::mapping::parameter_mapping::<auv_sonar::SonarFmu>(
        &[],
        &[("seabed_file", "seabed_files_match_the_built_in_profiles")],
    );
    assert!(findings.is_empty(), "{findings:#?}");
}
