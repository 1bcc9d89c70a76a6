//! The workloads the benchmarks time, shared by `benches/fmi.rs` and the
//! tests that check the two implementations of each compute the same thing:
//! the closed loop of the paper (u_d = 2 m/s, z_d = 20 m, 10 ms) natively on
//! the libraries, and through the C ABI of the packaged FMUs.

pub mod cosim;
pub mod vehicle;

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

/// The state the single plant step starts from (u = 2 m/s at 20 m, level).
pub const PLANT_STEP_STATE: State = State {
    u: 2.0,
    w: 0.0,
    q: 0.0,
    theta: 0.0,
    z: 20.0,
    x: 0.0,
};

/// The inputs held over the single plant step (near the 2 m/s trim).
pub const PLANT_STEP_INPUTS: Inputs = Inputs {
    f_p: 0.03,
    delta: -0.1,
    z_h: 0.0,
    m_p: 0.0,
};

/// The plant FMU initialised at [`PLANT_STEP_STATE`] with
/// [`PLANT_STEP_INPUTS`] set: the C ABI side of the single plant step.
pub fn plant_step_instance<'a>(
    fmu: &'a LoadedFmu,
    name: &str,
    callbacks: &sys::fmi2CallbackFunctions,
) -> Instance<'a> {
    let (s, i) = (PLANT_STEP_STATE, PLANT_STEP_INPUTS);
    initialised(
        fmu,
        name,
        callbacks,
        &[
            ("u0", s.u),
            ("w0", s.w),
            ("q0", s.q),
            ("theta0", s.theta),
            ("z0", s.z),
            ("x0", s.x),
            ("F_P", i.f_p),
            ("delta", i.delta),
            ("Z_H", i.z_h),
            ("M_P", i.m_p),
        ],
    )
}

/// The closed loop's initial state: u0 = 1 m/s at the surface (the plant
/// FMU's start values).
const LOOP_START: State = State {
    u: 1.0,
    w: 0.0,
    q: 0.0,
    theta: 0.0,
    z: 0.0,
    x: 0.0,
};

/// The measurements the controller gets in the native closed loop.
fn measured(s: &State) -> Measurements {
    Measurements::new(s.u, s.z, s.theta, s.q)
}

/// The native closed loop: library plant and controller, `steps` steps
/// from u0 = 1 m/s at the surface; returns the final depth, and the
/// controller's measurements at each step when `record` is given.
fn closed_loop(steps: usize, mut record: Option<&mut Vec<Measurements>>) -> f64 {
    let vehicle = Vehicle::new(VehicleParams::REMUS).unwrap_or_else(|e| panic!("{e}"));
    let integrator = Integrator::default();
    let mut s = LOOP_START;
    let mut c = native_controller();
    for k in 0..steps {
        let m = measured(&s);
        if let Some(r) = record.as_mut() {
            r.push(m);
        }
        let o = c.step(k as f64 * H, H, &m, &REFS);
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

/// The native closed loop of `steps` steps; returns the final depth.
pub fn native_closed_loop(steps: usize) -> f64 {
    closed_loop(steps, None)
}

/// The measurements (u, z) the controller gets over the first `steps`
/// steps of the native closed loop: replayed to time the controller alone
/// on the trajectory it is made for (with constant measurements its
/// observer winds up and the cost of `sin`/`pow` drifts with the state).
pub fn recorded_measurements(steps: usize) -> Vec<Measurements> {
    let mut record = Vec::with_capacity(steps);
    closed_loop(steps, Some(&mut record));
    record
}

/// The paper's setting for the controller FMU: its depth and speed sensor
/// settings all 0, i.e. exact measurements at every communication point
/// (what `ideal_sensors` means; the default settings describe the default
/// AuvDepthSensor).
pub const PAPER_SENSORS: [(&str, f64); 8] = [
    ("sigma_z", 0.0),
    ("resolution_z", 0.0),
    ("rate_z", 0.0),
    ("latency_z", 0.0),
    ("sigma_u", 0.0),
    ("resolution_u", 0.0),
    ("rate_u", 0.0),
    ("latency_u", 0.0),
];

/// The controller's defaults with [`PAPER_SENSORS`].
pub const PAPER_PARAMS: ControllerParams = {
    let mut p = ControllerParams::DEFAULT;
    p.estimator.channels[0] = auv_control::Channel::EXACT;
    p.estimator.channels[1] = auv_control::Channel::EXACT;
    p
};

/// A controller as the native closed loop starts it.
pub fn native_controller() -> Controller {
    native_controller_with(PAPER_PARAMS)
}

/// A controller with the settings `p`, started as the native closed loop
/// starts it.
pub fn native_controller_with(p: ControllerParams) -> Controller {
    Controller::new(p, &measured(&LOOP_START), &REFS, 0.0).unwrap_or_else(|e| panic!("{e}"))
}

/// Step `c` through the recorded measurements; returns the sum of the fin
/// commands (so that nothing is optimised away, and to compare).
pub fn native_controller_replay(c: &mut Controller, record: &[Measurements]) -> f64 {
    record
        .iter()
        .enumerate()
        .map(|(k, m)| c.step(k as f64 * H, H, m, &REFS).delta)
        .sum()
}

/// Both packaged FMUs loaded with dlopen, instantiated and initialised.
pub struct FmuLoop<'a> {
    /// The plant instance.
    pub plant: Instance<'a>,
    /// The controller instance.
    pub controller: Instance<'a>,
    vr: [u32; 8],
    t: f64,
    plant_fns: Exchange,
    controller_fns: Exchange,
}

/// The entry points a master calls every step, resolved once (as a
/// compiled master does), not looked up per call.
#[derive(Clone, Copy)]
struct Exchange {
    get_real: unsafe extern "C" fn(
        sys::fmi2Component,
        *const sys::fmi2ValueReference,
        usize,
        *mut f64,
    ) -> sys::fmi2Status,
    set_real: unsafe extern "C" fn(
        sys::fmi2Component,
        *const sys::fmi2ValueReference,
        usize,
        *const f64,
    ) -> sys::fmi2Status,
    do_step:
        unsafe extern "C" fn(sys::fmi2Component, f64, f64, sys::fmi2Boolean) -> sys::fmi2Status,
}

impl Exchange {
    fn of(api: &fmi2_testkit::Api) -> Exchange {
        Exchange {
            get_real: api.get_real.expect("fmi2GetReal exported"),
            set_real: api.set_real.expect("fmi2SetReal exported"),
            do_step: api.do_step.expect("fmi2DoStep exported"),
        }
    }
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
    initialised(fmu, name, callbacks, &[])
}

/// An instance of `fmu`, initialised at t = 0 with the Real variables
/// `start` (name, value) set in Initialization Mode, so that a benchmark
/// through the C ABI starts from the same state as its native counterpart
/// (the work per step of the observer and of `sin`/`pow` depends on it).
pub fn initialised<'a>(
    fmu: &'a LoadedFmu,
    name: &str,
    callbacks: &sys::fmi2CallbackFunctions,
    start: &[(&str, f64)],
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
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    for (variable, value) in start {
        let vr = fmu
            .vr(variable)
            .unwrap_or_else(|| panic!("{name}: no variable {variable}"));
        assert_eq!(f.set_real(&[vr], &[*value]), OK, "{name}: set {variable}");
    }
    assert_eq!(f.exit_init(), OK);
    f
}

impl<'a> FmuLoop<'a> {
    /// Instantiate and initialise both (no logging), the controller in the
    /// paper's setting ([`PAPER_SENSORS`]).
    pub fn new(loaded: &'a Loaded) -> FmuLoop<'a> {
        FmuLoop::with_controller_start(loaded, &PAPER_SENSORS)
    }

    /// Instantiate and initialise both (no logging), the controller with
    /// the start values `start` (none: the FMU's defaults).
    pub fn with_controller_start(loaded: &'a Loaded, start: &[(&str, f64)]) -> FmuLoop<'a> {
        let callbacks = Host::silent_callbacks();
        let vr = |f: &LoadedFmu, n: &str| f.vr(n).unwrap_or_else(|| panic!("no variable {n}"));
        let (p, c) = (&loaded.plant, &loaded.controller);
        FmuLoop {
            plant: instance(p, "bench-plant", &callbacks),
            controller: initialised(c, "bench-controller", &callbacks, start),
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
            plant_fns: Exchange::of(&p.api),
            controller_fns: Exchange::of(&c.api),
        }
    }

    /// One Gauss-Seidel step (controller, then plant) with every value
    /// passed through fmi2GetReal/fmi2SetReal, as a compiled master does
    /// (stack arrays, no allocation).
    pub fn step(&mut self) {
        let [p_fp, p_delta, p_u, p_z, c_fp, c_delta, c_u, c_z] = self.vr;
        let (pa, ca) = (self.plant_fns, self.controller_fns);
        let (p, c) = (self.plant.c, self.controller.c);
        let mut y = [0.0; 2];
        let mut cmd = [0.0; 2];
        // SAFETY: live instances, arrays of the lengths passed.
        let ok = unsafe {
            [
                (pa.get_real)(p, [p_u, p_z].as_ptr(), 2, y.as_mut_ptr()),
                (ca.set_real)(c, [c_u, c_z].as_ptr(), 2, y.as_ptr()),
                (ca.do_step)(c, self.t, H, 1),
                (ca.get_real)(c, [c_fp, c_delta].as_ptr(), 2, cmd.as_mut_ptr()),
                (pa.set_real)(p, [p_fp, p_delta].as_ptr(), 2, cmd.as_ptr()),
                (pa.do_step)(p, self.t, H, 1),
            ]
        };
        assert_eq!(ok, [OK; 6]);
        self.t += H;
    }

    /// Step the controller alone through the recorded measurements from
    /// t = 0, as a master does: fmi2SetReal(u, z), fmi2DoStep,
    /// fmi2GetReal(F_P, delta). The instance must be at t = 0 (freshly
    /// initialised, or restored to such a state). Returns the sum of the fin
    /// commands.
    pub fn controller_replay(&self, record: &[Measurements]) -> f64 {
        let [_, _, _, _, c_fp, c_delta, c_u, c_z] = self.vr;
        let (api, c) = (self.controller_fns, self.controller.c);
        let mut cmd = [0.0; 2];
        let mut sum = 0.0;
        for (k, m) in record.iter().enumerate() {
            // SAFETY: a live instance, arrays of the lengths passed.
            let ok = unsafe {
                [
                    (api.set_real)(c, [c_u, c_z].as_ptr(), 2, [m.u, m.z].as_ptr()),
                    (api.do_step)(c, k as f64 * H, H, 1),
                    (api.get_real)(c, [c_fp, c_delta].as_ptr(), 2, cmd.as_mut_ptr()),
                ]
            };
            assert_eq!(ok, [OK; 3]);
            sum += cmd[1];
        }
        sum
    }

    /// The plant's depth.
    pub fn z(&self) -> f64 {
        self.plant.get_real(&[self.vr[3]]).1[0]
    }
}
