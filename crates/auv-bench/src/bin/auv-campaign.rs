//! One Monte-Carlo worker: closed-loop runs of the packaged AuvPlant and
//! AuvController FMUs (loaded with dlopen, Gauss-Seidel, 10 ms), or of the
//! realistic four-FMU vehicle (AuvController -> AuvThruster -> AuvPlant ->
//! AuvDepthSensor, in that order, as the fmpy runner steps it), one per
//! line of JSON on stdin, one line of JSON metrics per run on stdout.
//! Driven by `python -m auvsim campaign` (python/auvsim/campaign.py), which
//! draws the runs and distributes them on Dask.
//!
//! Input line:  {"index": 7, "duration": 60.0, "plant": {"Z_wdot": -30.1, ...},
//!               "controller": {"gamma0_z": 0.1, ...} (optional, Real parameters),
//!               "z_h": [amplitude, phase], "m_p": [amplitude, phase]}
//!   with Z_H = a sin(t + phase), M_P = a cos(1.5 t + phase).
//! Output line: {"index": 7, "z_settle": ..., "overshoot": ..., "final_error": ...,
//!               "last_error": ..., "delta_peak_deg": ..., "delta_chatter_deg": ...,
//!               "F_P_chatter": ..., "fin_std_deg": ..., "breaches": ..., "closest_z": ...,
//!               "closest_u": ...,
//!               "first_breach_t": null | t, "failed": null | "message"}
//!
//! Usage: auv-campaign [DIST]   (DIST: folder with the .fmu files, default dist/)

use std::io::{BufRead, Write};
use std::path::PathBuf;

use auv_bench::{H, Loaded};
use fmi2_testkit::{Host, Instance, LoadedFmu, OK, sys};
use serde_json::{Value, json};

struct Run {
    index: u64,
    duration: f64,
    plant: Vec<(String, f64)>,
    controller: Vec<(String, f64)>,
    controller_flags: Vec<(String, bool)>,
    z_h: (f64, f64),
    m_p: (f64, f64),
    devices: bool,
    sensor_seed: i32,
}

fn pair(v: &Value) -> (f64, f64) {
    (v[0].as_f64().unwrap_or(0.0), v[1].as_f64().unwrap_or(0.0))
}

fn parse(line: &str) -> Result<Run, String> {
    let v: Value = serde_json::from_str(line).map_err(|e| format!("bad input line: {e}"))?;
    let reals = |key: &str| -> Vec<(String, f64)> {
        v[key]
            .as_object()
            .map(|m| {
                m.iter()
                    .map(|(k, x)| (k.clone(), x.as_f64().unwrap_or(f64::NAN)))
                    .collect()
            })
            .unwrap_or_default()
    };
    let (plant, controller) = (reals("plant"), reals("controller"));
    let controller_flags = v["controller_flags"]
        .as_object()
        .map(|m| {
            m.iter()
                .map(|(k, x)| (k.clone(), x.as_bool().unwrap_or(false)))
                .collect()
        })
        .unwrap_or_default();
    Ok(Run {
        index: v["index"].as_u64().ok_or("no index")?,
        duration: v["duration"].as_f64().unwrap_or(60.0),
        plant,
        controller,
        controller_flags,
        z_h: pair(&v["z_h"]),
        m_p: pair(&v["m_p"]),
        devices: v["devices"].as_bool().unwrap_or(false),
        sensor_seed: i32::try_from(v["sensor_seed"].as_i64().unwrap_or(1)).unwrap_or(1),
    })
}

fn vr(f: &LoadedFmu, name: &str) -> Result<u32, String> {
    f.vr(name).ok_or_else(|| format!("no variable {name}"))
}

fn instance<'a>(f: &'a LoadedFmu, name: &str) -> Result<Instance<'a>, String> {
    let callbacks = Host::silent_callbacks();
    Instance::instantiate_with(
        &f.api,
        Some(name),
        sys::fmi2Type_fmi2CoSimulation,
        Some(&f.guid),
        None,
        Some(&callbacks),
        false,
    )
    .ok_or_else(|| format!("{name}: fmi2Instantiate failed"))
}

/// AuvThruster and AuvDepthSensor, for the four-FMU vehicle.
struct Devices {
    thruster: LoadedFmu,
    sensor: LoadedFmu,
}

/// The devices in the loop: instances and the value references the loop
/// exchanges every step.
struct DeviceLoop<'a> {
    thruster: Instance<'a>,
    sensor: Instance<'a>,
    /// Thruster: F_demand, u, thrust.
    t_vr: [u32; 3],
    /// Sensor: z_true, u_true, theta_true, q_true, then the four measurements.
    s_vr: [u32; 8],
}

fn device_loop<'a>(d: &'a Devices, seed: i32) -> Result<DeviceLoop<'a>, String> {
    let thruster = instance(&d.thruster, "campaign-thruster")?;
    let sensor = instance(&d.sensor, "campaign-sensor")?;
    let tv = |n: &str| vr(&d.thruster, n);
    let sv = |n: &str| vr(&d.sensor, n);
    let t_vr = [tv("F_demand")?, tv("u")?, tv("thrust")?];
    let s_vr = [
        sv("z_true")?,
        sv("u_true")?,
        sv("theta_true")?,
        sv("q_true")?,
        sv("z_meas")?,
        sv("u_meas")?,
        sv("theta_meas")?,
        sv("q_meas")?,
    ];
    let seed_vr = sv("seed")?;
    if sensor.set_integer(&[seed_vr], &[seed]) != OK {
        return Err("sensor seed".into());
    }
    Ok(DeviceLoop {
        thruster,
        sensor,
        t_vr,
        s_vr,
    })
}

fn simulate(loaded: &Loaded, devices: &Devices, run: &Run) -> Result<Value, String> {
    let (pf, cf) = (&loaded.plant, &loaded.controller);
    let plant = instance(pf, "campaign-plant")?;
    let controller = instance(cf, "campaign-controller")?;
    let dev = if run.devices {
        Some(device_loop(devices, run.sensor_seed)?)
    } else {
        None
    };
    let st = |s: u32, what: &str| {
        if s == OK {
            Ok(())
        } else {
            Err(format!("{what}: status {s}"))
        }
    };
    for (name, value) in &run.plant {
        st(plant.set_real(&[vr(pf, name)?], &[*value]), name)?;
    }
    for (name, value) in &run.controller {
        st(controller.set_real(&[vr(cf, name)?], &[*value]), name)?;
    }
    for (name, value) in &run.controller_flags {
        st(
            controller.set_boolean(&[vr(cf, name)?], &[i32::from(*value)]),
            name,
        )?;
    }
    let mut all = vec![&plant, &controller];
    if let Some(d) = &dev {
        all.extend([&d.thruster, &d.sensor]);
    }
    for f in &all {
        st(f.setup(0.0, None), "fmi2SetupExperiment")?;
        st(f.enter_init(), "fmi2EnterInitializationMode")?;
    }
    let [p_fp, p_delta, p_zh, p_mp, p_u, p_z] =
        ["F_P", "delta", "Z_H", "M_P", "u", "z"].map(|n| vr(pf, n));
    let (p_fp, p_delta, p_zh, p_mp, p_u, p_z) = (p_fp?, p_delta?, p_zh?, p_mp?, p_u?, p_z?);
    let [
        c_u,
        c_z,
        c_fp,
        c_delta,
        c_e_z,
        c_f_z,
        c_e_u,
        c_f_u,
        c_theta,
        c_q,
    ] = [
        "u",
        "z",
        "F_P",
        "delta",
        "e_z",
        "funnel_z",
        "e_u",
        "funnel_u",
        "theta_meas",
        "q_meas",
    ]
    .map(|n| vr(cf, n));
    let (c_u, c_z, c_fp, c_delta) = (c_u?, c_z?, c_fp?, c_delta?);
    let (c_e_z, c_f_z, c_e_u, c_f_u) = (c_e_z?, c_f_z?, c_e_u?, c_f_u?);
    let c_meas = [c_z, c_u, c_theta?, c_q?];
    let c_breaches = vr(cf, "funnel_breaches")?;
    let [p_theta, p_q] = ["theta", "q"].map(|n| vr(pf, n));
    let p_truth = [p_z, p_u, p_theta?, p_q?];
    // Initialisation Mode: the measurements the controller starts from.
    let measured = |dev: &Option<DeviceLoop>| -> Result<Vec<f64>, String> {
        let (s, truth) = plant.get_real(&p_truth);
        st(s, "plant outputs")?;
        match dev {
            None => Ok(truth),
            Some(d) => {
                st(d.sensor.set_real(&d.s_vr[..4], &truth), "sensor inputs")?;
                let (s, y) = d.sensor.get_real(&d.s_vr[4..]);
                st(s, "sensor outputs")?;
                Ok(y)
            }
        }
    };
    let y = measured(&dev)?;
    st(controller.set_real(&c_meas, &y), "controller inputs")?;
    if let Some(d) = &dev {
        let (_, fp) = controller.get_real(&[c_fp]);
        let (_, u) = plant.get_real(&[p_u]);
        st(
            d.thruster.set_real(&d.t_vr[..2], &[fp[0], u[0]]),
            "thruster inputs",
        )?;
    }
    for f in &all {
        st(f.exit_init(), "fmi2ExitInitializationMode")?;
    }

    let n = (run.duration / H).round() as usize;
    let (mut z_settle, mut overshoot, mut delta_peak) = (0.0f64, 0.0f64, 0.0f64);
    let (mut closest_z, mut closest_u) = (0.0f64, 0.0f64);
    let (mut d_sq, mut f_sq, mut n_chat) = (0.0, 0.0, 0usize);
    let (mut last_delta, mut last_fp) = (f64::NAN, f64::NAN);
    let mut last_error = 0.0f64;
    let mut first_breach = f64::NAN;
    let mut z = 0.0;
    let (mut fin_sum, mut fin_sq, mut fin_n) = (0.0, 0.0, 0usize);
    // The loop's buffers (no allocation per step).
    let (mut y, mut o, mut truth) = ([0.0; 4], [0.0; 6], [0.0; 4]);
    let (mut one, mut count) = ([0.0; 1], [0i32; 1]);
    let c_out = [c_fp, c_delta, c_e_z, c_f_z, c_e_u, c_f_u];
    for k in 0..n {
        let t = k as f64 * H;
        let s = match &dev {
            None => plant.get_real_into(&p_truth, &mut y),
            Some(d) => d.sensor.get_real_into(&d.s_vr[4..], &mut y),
        };
        st(s, "measurements")?;
        st(controller.set_real(&c_meas, &y), "controller inputs")?;
        st(controller.do_step(t, H), "controller fmi2DoStep")?;
        st(
            controller.get_real_into(&c_out, &mut o),
            "controller outputs",
        )?;
        let thrust = match &dev {
            None => o[0],
            Some(d) => {
                st(plant.get_real_into(&[p_u], &mut one), "plant u")?;
                st(
                    d.thruster.set_real(&d.t_vr[..2], &[o[0], one[0]]),
                    "thruster inputs",
                )?;
                st(d.thruster.do_step(t, H), "thruster fmi2DoStep")?;
                st(d.thruster.get_real_into(&d.t_vr[2..], &mut one), "thrust")?;
                one[0]
            }
        };
        let zh = run.z_h.0 * (t + run.z_h.1).sin();
        let mp = run.m_p.0 * (1.5 * t + run.m_p.1).cos();
        st(
            plant.set_real(&[p_fp, p_delta, p_zh, p_mp], &[thrust, o[1], zh, mp]),
            "plant inputs",
        )?;
        st(plant.do_step(t, H), "plant fmi2DoStep")?;
        if let Some(d) = &dev {
            st(plant.get_real_into(&p_truth, &mut truth), "plant outputs")?;
            st(d.sensor.set_real(&d.s_vr[..4], &truth), "sensor inputs")?;
            st(d.sensor.do_step(t, H), "sensor fmi2DoStep")?;
        }
        st(plant.get_real_into(&[p_z], &mut one), "plant z")?;
        z = one[0];
        if t >= 40.0 {
            fin_sum += o[1];
            fin_sq += o[1] * o[1];
            fin_n += 1;
        }
        let t_end = t + H;
        if (z - 20.0).abs() > 0.4 {
            z_settle = t_end;
        }
        overshoot = overshoot.max(z - 20.0);
        delta_peak = delta_peak.max(o[1].abs());
        closest_z = closest_z.max(o[2].abs() / o[3]);
        closest_u = closest_u.max(o[4].abs() / o[5]);
        if t >= 10.0 && last_delta.is_finite() {
            d_sq += (o[1] - last_delta).powi(2);
            f_sq += (o[0] - last_fp).powi(2);
            n_chat += 1;
        }
        (last_delta, last_fp) = (o[1], o[0]);
        if first_breach.is_nan() {
            st(
                controller.get_integer_into(&[c_breaches], &mut count),
                "funnel_breaches",
            )?;
            if count[0] > 0 {
                first_breach = t;
            }
        }
        if t_end > run.duration - 10.0 {
            last_error = last_error.max((z - 20.0).abs());
        }
    }
    let (_, breaches) = controller.get_integer(&[c_breaches]);
    let chat = |sq: f64| {
        if n_chat > 0 {
            (sq / n_chat as f64).sqrt()
        } else {
            0.0
        }
    };
    Ok(json!({
        "index": run.index,
        "z_settle": z_settle,
        "overshoot": overshoot,
        "final_error": (z - 20.0).abs(),
        "last_error": last_error,
        "delta_peak_deg": delta_peak.to_degrees(),
        "delta_chatter_deg": chat(d_sq).to_degrees(),
        "F_P_chatter": chat(f_sq),
        "fin_std_deg": if fin_n > 0 {
            let mean = fin_sum / fin_n as f64;
            (fin_sq / fin_n as f64 - mean * mean).max(0.0).sqrt().to_degrees()
        } else {
            0.0
        },
        "breaches": breaches.first().copied().unwrap_or(-1),
        "closest_z": closest_z,
        "closest_u": closest_u,
        "first_breach_t": if first_breach.is_nan() { Value::Null } else { json!(first_breach) },
        "failed": Value::Null,
    }))
}

fn main() {
    let dist = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(auv_bench::dist);
    let work = std::env::temp_dir().join(format!("auv-campaign-{}", std::process::id()));
    let code = match run_all(&dist, &work) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("auv-campaign: {e}");
            1
        }
    };
    let _ = std::fs::remove_dir_all(&work);
    std::process::exit(code);
}

fn run_all(dist: &std::path::Path, work: &std::path::Path) -> Result<(), String> {
    let loaded = Loaded::open_from(dist, work)?;
    let devices = Devices {
        thruster: LoadedFmu::open(&dist.join("AuvThruster.fmu"), work)?,
        sensor: LoadedFmu::open(&dist.join("AuvDepthSensor.fmu"), work)?,
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for line in std::io::stdin().lock().lines() {
        let line = line.map_err(|e| e.to_string())?;
        if line.trim().is_empty() {
            continue;
        }
        let run = parse(&line)?;
        let result = simulate(&loaded, &devices, &run)
            .unwrap_or_else(|e| json!({"index": run.index, "failed": e}));
        writeln!(out, "{result}").map_err(|e| e.to_string())?;
    }
    Ok(())
}
