//! Tuning sweeps of the controller on the native four-FMU vehicle
//! (`auv_bench::vehicle`): reads one JSON object of settings per line on
//! stdin, prints one JSON line of metrics (means and worst over the seeds
//! and cases asked for).
//!
//! Usage: cargo run --release -p auv-bench --example tune -- [SEEDS] [CASES]
//!   CASES: comma-separated of nominal, hydro-0.8, hydro-1.2, all-0.8,
//!   all-1.2, ahrs, ideal (default nominal).

use std::io::BufRead;

use auv_bench::vehicle::{apply_overrides, metrics, named_case, simulate};
use serde_json::{Value, json};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3);
    let cases: Vec<String> = args
        .get(2)
        .map_or("nominal", String::as_str)
        .split(',')
        .map(str::to_owned)
        .collect();
    let duration: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(90.0);
    for line in std::io::stdin().lock().lines() {
        let Ok(line) = line else { break };
        let v: Value = serde_json::from_str(&line).unwrap_or(json!({}));
        let mut out = serde_json::Map::new();
        for name in &cases {
            let mut rows = Vec::new();
            for seed in 1..=seeds {
                let mut c = named_case(name, seed);
                if name.contains("ahrs") || v.get("attitude").and_then(Value::as_bool) == Some(true)
                {
                    c.controller.estimator.attitude = true;
                }
                apply_overrides(&mut c, &v);
                c.duration = duration;
                if let Some(seed) = v.get("seed_override").and_then(Value::as_u64) {
                    c.seed = seed;
                }
                let tr = simulate(&c);
                if let Some(f) = &tr.failed {
                    rows.push(json!({"failed": f}));
                    continue;
                }
                rows.push(serde_json::to_value(metrics(&tr, 20.0, 2.0)).unwrap_or_default());
            }
            let keys = [
                "u_rms",
                "f_p_increments",
                "theta_error_rms",
                "q_error_rms",
                "last_10s",
                "rms_60_90",
                "fin_std",
                "fin_increments",
                "fin_dev_ma",
                "breaches",
                "closest_z",
                "settle_2pct",
                "overshoot",
            ];
            let mut m = serde_json::Map::new();
            let failed = rows.iter().filter(|r| r.get("failed").is_some()).count();
            for k in keys {
                let xs: Vec<f64> = rows
                    .iter()
                    .filter_map(|r| r.get(k).and_then(Value::as_f64))
                    .collect();
                let mean = xs.iter().sum::<f64>() / xs.len().max(1) as f64;
                let max = xs.iter().copied().fold(f64::NAN, f64::max);
                m.insert(k.into(), json!([mean, max]));
            }
            m.insert("failed".into(), json!(failed));
            out.insert(name.clone(), Value::Object(m));
        }
        println!("{}", Value::Object(out));
    }
}
