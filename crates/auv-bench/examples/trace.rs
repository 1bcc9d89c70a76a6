//! Print a coarse trace of one native vehicle run (a debugging aid for
//! tuning): `trace [CASE] [SEED] [EVERY] [JSON overrides]`.
use auv_bench::vehicle::{apply_overrides, named_case, simulate};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("nominal", String::as_str);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let every: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(100);
    let mut case = named_case(name, seed);
    if let Some(v) = args.get(4).and_then(|s| serde_json::from_str(s).ok()) {
        apply_overrides(&mut case, &v);
    }
    let tr = simulate(&case);
    if let Some(f) = &tr.failed {
        println!("failed: {f}");
    }
    for k in (0..tr.t.len()).step_by(every.max(1)) {
        let o = &tr.out[k];
        println!(
            "t {:6.2} z {:7.3} zd {:7.3} zhat {:7.3} th {:6.2} thhat {:6.2} q {:6.2} qhat {:6.2} u {:5.3} uhat {:5.3} d {:6.2} fp {:6.2} T {:6.2} ez {:7.4} Fz {:6.4} eu {:7.4} Fu {:6.4} br {}",
            tr.t[k],
            tr.z[k],
            o.z_d,
            o.z_hat,
            tr.theta[k].to_degrees(),
            o.theta_hat.to_degrees(),
            tr.q[k].to_degrees(),
            o.q_hat.to_degrees(),
            tr.u[k],
            o.u_hat,
            o.delta.to_degrees(),
            o.f_p,
            tr.thrust[k],
            o.e_z,
            o.funnel_z,
            o.e_u,
            o.funnel_u,
            o.breaches
        );
    }
}
