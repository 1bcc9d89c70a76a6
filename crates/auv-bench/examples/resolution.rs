//! Print what the controller's estimate resolves with its defaults and
//! with the AHRS (funnel floors and boundary layers): `resolution`.
use auv_control::{Controller, ControllerParams, Measurements, References};

fn main() {
    let r = References {
        u: 2.0,
        z: 20.0,
        ..References::default()
    };
    let m = Measurements::new(1.0, 0.0, 0.0, 0.0);
    for (name, attitude, ideal) in [
        ("depth only", false, false),
        ("AHRS", true, false),
        ("ideal", false, true),
    ] {
        let mut p = ControllerParams::DEFAULT;
        p.estimator.attitude = attitude;
        p.estimator.ideal = ideal;
        let c = Controller::new(p, &m, &r, 0.0).expect("controller");
        let (depth, speed) = c.funnel_shapes();
        let (lz, lu) = c.layers();
        println!(
            "{name}: depth floor {:.4} m, speed floor {:.4} m/s, layers: depth {:.4} m/s, speed {:.5} m/s",
            depth.gamma_inf, speed.gamma_inf, lz, lu
        );
    }
}
