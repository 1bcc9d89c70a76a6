//! Run one co-simulation of packaged FMUs natively (`auv_bench::cosim`, the
//! twin of the fmpy master `python/auvsim/master.py`) and write its
//! recording as a NumPy `.npy` file. Driven by `auvsim.native`, which
//! describes a `scenarios.System` as JSON.

use std::collections::HashMap;
use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

use auv_bench::cosim::{self, System};

const HELP: &str = "\
usage: auv-master [--cache DIR] SYSTEM.json OUT.npy [SYSTEM.json OUT.npy ...]

Runs the co-simulation SYSTEM.json describes (- reads it from stdin) with the
packaged FMUs it names, the same FMI calls in the same order as the fmpy
master of python/auvsim/master.py, and writes the recorded variables at every
communication point to OUT.npy (a structured array: time, fmu.variable ...).
With several pairs the systems run one after the other in this process, each
distinct archive unpacked and loaded once for all of them (- only once).

--cache DIR (before the pairs): unpack each archive once into
DIR/<hash of its bytes>-<length>/ and load it from there in this and every
later process given the same DIR (a campaign worker's processes; DIR is
created if missing and never cleaned up by auv-master). Without it the
archives go to a temporary folder removed on exit.

SYSTEM.json: {\"fmus\": [[name, path.fmu], ...], \"connections\": [\"a.x -> b.y\", ...],
  \"order\": [name, ...], \"coupling\": \"gauss-seidel\" | \"jacobi\",
  \"start_values\": [[name, [[variable, value], ...]], ...],
  \"signals\": [[name, [[variable, {\"kind\": \"constant\", \"value\": v} |
      {\"kind\": \"sine\" | \"cosine\", \"amplitude\": a, \"omega\": w, \"phase\": p} |
      {\"kind\": \"samples\", \"start\": t0, \"step\": h, \"values\": [one per point]}], ...]], ...],
  \"record\": [[name, [variable, ...]], ...], \"start_time\": 0, \"stop_time\": T, \"step\": h}

Exit status 0 on success; 1 with the failing system, FMU, call, time and its
last log messages on stderr (the recordings of the systems before it are
written); 2 on a usage error.";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{HELP}");
        return ExitCode::SUCCESS;
    }
    let (cache, args) = match args.split_first() {
        Some((flag, rest)) if flag == "--cache" => match rest.split_first() {
            Some((dir, rest)) => (Some(PathBuf::from(dir)), rest.to_vec()),
            None => (None, Vec::new()),
        },
        _ => (None, args),
    };
    let stdin_uses = args.iter().step_by(2).filter(|a| *a == "-").count();
    if args.is_empty() || !args.len().is_multiple_of(2) || stdin_uses > 1 {
        eprintln!("{HELP}");
        return ExitCode::from(2);
    }
    let work = std::env::temp_dir().join(format!("auv-master-{}", std::process::id()));
    let unpack = match &cache {
        Some(dir) => {
            if let Err(e) = std::fs::create_dir_all(dir) {
                eprintln!("auv-master: --cache {}: {e}", dir.display());
                return ExitCode::from(1);
            }
            cosim::Unpack::Cached(dir)
        }
        None => cosim::Unpack::Into(&work),
    };
    let result = run_all(&args, unpack);
    let _ = std::fs::remove_dir_all(&work);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("auv-master: {e}");
            ExitCode::from(1)
        }
    }
}

/// Each `(SYSTEM.json, OUT.npy)` pair of `args` in turn, the archives
/// loaded once; the first failure ends the run, named by its description.
fn run_all(args: &[String], unpack: cosim::Unpack) -> Result<(), String> {
    let mut models = HashMap::new();
    for pair in args.chunks(2) {
        let (system, out) = (&pair[0], PathBuf::from(&pair[1]));
        run(system, &out, unpack, &mut models).map_err(|e| {
            if args.len() > 2 {
                format!("{system}: {e}")
            } else {
                e
            }
        })?;
    }
    Ok(())
}

fn run(
    system: &str,
    out: &std::path::Path,
    unpack: cosim::Unpack,
    models: &mut HashMap<PathBuf, cosim::Model>,
) -> Result<(), String> {
    let text = if system == "-" {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(|e| format!("stdin: {e}"))?;
        s
    } else {
        std::fs::read_to_string(system).map_err(|e| format!("{system}: {e}"))?
    };
    let system: System =
        serde_json::from_str(&text).map_err(|e| format!("system description: {e}"))?;
    cosim::load_into(models, &system, unpack).map_err(|e| e.to_string())?;
    let recording = cosim::simulate(&system, models).map_err(|e| e.to_string())?;
    let bytes = recording.to_npy().map_err(|e| e.to_string())?;
    std::fs::write(out, bytes).map_err(|e| format!("{}: {e}", out.display()))
}
