//! The workloads the benchmarks time, shared by `benches/fmi.rs` and the
//! tests that check the two implementations of each compute the same thing:
//! the closed loop of the paper (u_d = 2 m/s, z_d = 20 m, 10 ms) natively on
//! the libraries, and through the C ABI of the packaged FMUs.

use std::path::{Path, PathBuf};

use auv_control::{Controller, ControllerParams, Measurements, References};
use auv_dynamics::{Inputs, Integrator, State, Vehicle, VehicleParams};
use fmi2_testkit::{Host, Instance, LoadedFmu, OK, sys};

/// Communication step [s].
pub const H: f64 = 0.01;

/// The workspace's `dist/` folder (the packaged FMUs).
pub fn dist() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../dist")
}

/// The paper's references.
pub const REFS: References = References {
    u: 2.0,
    u_dot: 0.0,
    z: 20.0,
    z_dot: 0.0,
    z_ddot: 0.0,
};

/// The native closed loop: library plant and controller, `steps` steps
/// from u0 = 1 m/s at the surface; returns the final depth.
pub fn native_closed_loop(steps: usize) -> f64 {
    let vehicle = Vehicle::new(VehicleParams::REMUS).unwrap_or_else(|e| panic!("{e}"));
    let integrator = Integrator::default();
    let mut s = State {
        u: 1.0,
        ..State::default()
    };
    let meas = |s: &State| Measurements {
        u: s.u,
        z: s.z,
        theta: s.theta,
        q: s.q,
    };
    let mut c = Controller::new(ControllerParams::DEFAULT, &meas(&s), &REFS)
        .unwrap_or_else(|e| panic!("{e}"));
    for k in 0..steps {
        let o = c.step(k as f64 * H, H, &meas(&s), &REFS);
        let inputs = Inputs {
            f_p: o.f_p,
            delta: o.delta,
            ..Inputs::default()
        };
        s = integrator
            .step(&vehicle, &s, &inputs, H)
            .unwrap_or_else(|e| panic!("{e}"));
    }
    s.z
}

/// Both packaged FMUs loaded with dlopen, instantiated and initialised.
pub struct FmuLoop<'a> {
    /// The plant instance.
    pub plant: Instance<'a>,
    /// The controller instance.
    pub controller: Instance<'a>,
    vr: [u32; 8],
    t: f64,
}

/// The two loaded libraries (they must outlive the instances).
pub struct Loaded {
    /// AuvPlant.
    pub plant: LoadedFmu,
    /// AuvController.
    pub controller: LoadedFmu,
}

impl Loaded {
    /// Load `dist/AuvPlant.fmu` and `dist/AuvController.fmu`, extracted to `work`.
    pub fn open(work: &Path) -> Result<Loaded, String> {
        Self::open_from(&dist(), work)
    }

    /// Load `AuvPlant.fmu` and `AuvController.fmu` from `dist`.
    pub fn open_from(dist: &Path, work: &Path) -> Result<Loaded, String> {
        Ok(Loaded {
            plant: LoadedFmu::open(&dist.join("AuvPlant.fmu"), work)?,
            controller: LoadedFmu::open(&dist.join("AuvController.fmu"), work)?,
        })
    }
}

fn instance<'a>(
    fmu: &'a LoadedFmu,
    name: &str,
    callbacks: &sys::fmi2CallbackFunctions,
) -> Instance<'a> {
    let f = Instance::instantiate_with(
        &fmu.api,
        Some(name),
        sys::fmi2Type_fmi2CoSimulation,
        Some(&fmu.guid),
        None,
        Some(callbacks),
        false,
    )
    .unwrap_or_else(|| panic!("{name}: fmi2Instantiate failed"));
    f.initialize();
    f
}

impl<'a> FmuLoop<'a> {
    /// Instantiate and initialise both (no logging).
    pub fn new(loaded: &'a Loaded) -> FmuLoop<'a> {
        let callbacks = Host::silent_callbacks();
        let vr = |f: &LoadedFmu, n: &str| f.vr(n).unwrap_or_else(|| panic!("no variable {n}"));
        let (p, c) = (&loaded.plant, &loaded.controller);
        FmuLoop {
            plant: instance(p, "bench-plant", &callbacks),
            controller: instance(c, "bench-controller", &callbacks),
            vr: [
                vr(p, "F_P"),
                vr(p, "delta"),
                vr(p, "u"),
                vr(p, "z"),
                vr(c, "F_P"),
                vr(c, "delta"),
                vr(c, "u"),
                vr(c, "z"),
            ],
            t: 0.0,
        }
    }

    /// One Gauss-Seidel step (controller, then plant) with every value
    /// passed through fmi2GetReal/fmi2SetReal, as a compiled master does
    /// (stack arrays, no allocation).
    pub fn step(&mut self) {
        let [p_fp, p_delta, p_u, p_z, c_fp, c_delta, c_u, c_z] = self.vr;
        let (pa, ca) = (self.plant.api, self.controller.api);
        let (p, c) = (self.plant.c, self.controller.c);
        let mut y = [0.0; 2];
        let mut cmd = [0.0; 2];
        // SAFETY: live instances, arrays of the lengths passed.
        let ok = unsafe {
            [
                pa.get_real.expect("exported")(p, [p_u, p_z].as_ptr(), 2, y.as_mut_ptr()),
                ca.set_real.expect("exported")(c, [c_u, c_z].as_ptr(), 2, y.as_ptr()),
                ca.do_step.expect("exported")(c, self.t, H, 1),
                ca.get_real.expect("exported")(c, [c_fp, c_delta].as_ptr(), 2, cmd.as_mut_ptr()),
                pa.set_real.expect("exported")(p, [p_fp, p_delta].as_ptr(), 2, cmd.as_ptr()),
                pa.do_step.expect("exported")(p, self.t, H, 1),
            ]
        };
        assert_eq!(ok, [OK; 6]);
        self.t += H;
    }

    /// The plant's depth.
    pub fn z(&self) -> f64 {
        self.plant.get_real(&[self.vr[3]]).1[0]
    }
}
