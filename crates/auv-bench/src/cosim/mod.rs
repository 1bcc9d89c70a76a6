//! A fixed-step FMI 2.0 Co-Simulation master over packaged FMUs loaded with
//! `dlopen`: the native twin of `python/auvsim/master.py`'s `CoSimulation`.
//!
//! It makes the same FMI calls as the fmpy master, in the same order and
//! with the same values: start values set per FMU as Reals, then Integers,
//! Booleans and Strings; `fmi2SetupExperiment` with the stop time; one
//! initialisation pass per FMU in which each FMU gets the connected values
//! seen so far and its signals at the start time; then Gauss-Seidel (each
//! FMU in `order` gets its inputs from the latest outputs and steps) or
//! Jacobi (all inputs from the outputs at the start of the step, then all
//! step). A system it runs therefore records what the fmpy master records,
//! bit for bit (`tests/test_native_master.py`), at the cost of the FMUs
//! alone: `python -m auvsim seabed-campaign` runs its six-FMU draws here.
//!
//! The system comes as JSON ([`System`]); the recording is a NumPy `.npy`
//! file of one structured row per communication point (`time` and
//! `fmu.variable` columns), as `CoSimulation.run` returns it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use fmi2_testkit::{Host, Instance, LoadedFmu, sys};

mod description;
mod error;
mod exchange;

use description::SET_ORDER;
pub use description::{Coupling, Kind, Signal, System, Variable, variables};
pub use error::MasterError;
use exchange::{Batch, Feed, Gather, Given, Link, Scratch, Unit, gathers, put};

/// The recorded columns: names and one row per communication point.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// `time`, then `fmu.variable`.
    pub columns: Vec<String>,
    /// Row-major, `columns.len()` values per row.
    pub rows: Vec<f64>,
}

/// A loaded archive and its variables.
pub struct Model {
    fmu: LoadedFmu,
    variables: HashMap<String, Variable>,
}

/// Where archives are unpacked: each into its own folder of a work folder,
/// or once into a cache folder shared by processes
/// ([`LoadedFmu::open_cached`]).
#[derive(Clone, Copy, Debug)]
pub enum Unpack<'a> {
    /// A fresh folder per archive under this one.
    Into(&'a Path),
    /// The cache folder: one folder per archive content, reused.
    Cached(&'a Path),
}

impl Model {
    /// Unpack `path` as `unpack` says and load it.
    pub fn open(path: &Path, unpack: Unpack) -> Result<Model, MasterError> {
        let load = |reason: String| MasterError::Load {
            path: path.to_path_buf(),
            reason,
        };
        let fmu = match unpack {
            Unpack::Into(work) => LoadedFmu::open(path, work),
            Unpack::Cached(cache) => LoadedFmu::open_cached(path, cache),
        }
        .map_err(load)?;
        let variables = variables(&fmu.model_description).map_err(load)?;
        Ok(Model { fmu, variables })
    }

    fn variable(&self, fmu: &str, name: &str) -> Result<Variable, MasterError> {
        self.variables
            .get(name)
            .copied()
            .ok_or_else(|| MasterError::Unknown {
                what: "variable",
                name: format!("{fmu}.{name}"),
            })
    }
}

/// The run's state: units, links, the latest connected outputs.
struct Run<'a> {
    host: &'a Host,
    units: Vec<Unit<'a>>,
    order: Vec<usize>,
    links: Vec<Link>,
    /// The latest value of each connected output (sources sorted by
    /// `(instance, variable)` as the fmpy master sorts them) ...
    latest: Vec<f64>,
    /// ... and whether it has been read yet (initialisation).
    seen: Vec<bool>,
    /// The units in instance-name order (Jacobi's reads).
    by_name: Vec<usize>,
    scratch: Scratch,
}

impl Run<'_> {
    /// The initialisation inputs of unit `u`: connected values seen so far,
    /// then its signals at `t` (a dict built as the fmpy master builds it).
    fn initial_inputs(&self, u: usize, t: f64) -> Vec<(String, Variable, Given<'static>)> {
        let mut values = Vec::new();
        for l in self
            .links
            .iter()
            .filter(|l| l.dst == u && self.seen[l.source])
        {
            let x = Given::Number(self.latest[l.source]);
            put(&mut values, &l.dst_name, l.dst_var, x);
        }
        for (name, var, s) in &self.units[u].signals {
            put(&mut values, name, *var, Given::Number(s.at(t)));
        }
        values
    }

    /// The stepping inputs of unit `u` as batches: every link (all sources
    /// are read by then), then the signals, in dict order, by type.
    fn plan_inputs(&self, u: usize) -> Result<Vec<Batch>, MasterError> {
        let mut feeds = Vec::new();
        for l in self.links.iter().filter(|l| l.dst == u) {
            put(&mut feeds, &l.dst_name, l.dst_var, Feed::Output(l.source));
        }
        for (i, (name, var, _)) in self.units[u].signals.iter().enumerate() {
            put(&mut feeds, name, *var, Feed::Signal(i));
        }
        let mut batches = Vec::new();
        for kind in SET_ORDER {
            let of_kind: Vec<_> = feeds.iter().filter(|(_, v, _)| v.kind == kind).collect();
            if let Some((name, _, _)) = of_kind.first().filter(|_| kind == Kind::String) {
                return Err(MasterError::Description(format!(
                    "{}.{name}: a String input cannot be connected or driven",
                    self.units[u].name
                )));
            }
            if !of_kind.is_empty() {
                batches.push(Batch {
                    kind,
                    vrs: of_kind.iter().map(|(_, v, _)| v.vr).collect(),
                    feeds: of_kind.iter().map(|(_, _, f)| *f).collect(),
                });
            }
        }
        Ok(batches)
    }

    /// Read the connected outputs of unit `u` into `latest`.
    fn refresh(&mut self, u: usize, t: f64) -> Result<(), MasterError> {
        self.read_outputs(u, t)?;
        for &s in &self.units[u].sources {
            self.seen[s] = true;
        }
        Ok(())
    }

    /// [`Run::refresh`] once every output has been seen (stepping).
    fn read_outputs(&mut self, u: usize, t: f64) -> Result<(), MasterError> {
        let unit = &self.units[u];
        unit.read(
            self.host,
            t,
            &unit.outputs,
            &mut self.latest,
            &mut self.scratch,
        )
    }

    /// Every unit's connected outputs, by instance in name order.
    fn refresh_all(&mut self, t: f64) -> Result<(), MasterError> {
        for i in 0..self.by_name.len() {
            self.refresh(self.by_name[i], t)?;
        }
        Ok(())
    }

    /// [`Run::refresh_all`] once every output has been seen (stepping).
    fn read_all(&mut self, t: f64) -> Result<(), MasterError> {
        for i in 0..self.by_name.len() {
            self.read_outputs(self.by_name[i], t)?;
        }
        Ok(())
    }

    fn set_inputs(&mut self, u: usize, t: f64) -> Result<(), MasterError> {
        let unit = &self.units[u];
        unit.set_batches(self.host, t, &self.latest, &mut self.scratch)
    }

    fn do_step(&self, u: usize, t: f64, h: f64) -> Result<(), MasterError> {
        let unit = &self.units[u];
        unit.check(self.host, "fmi2DoStep", t, unit.instance.do_step(t, h))
    }

    /// One communication step from `t`.
    fn step(&mut self, coupling: Coupling, t: f64, h: f64) -> Result<(), MasterError> {
        for i in 0..self.order.len() {
            let u = self.order[i];
            self.set_inputs(u, t)?;
            if coupling == Coupling::GaussSeidel {
                self.do_step(u, t, h)?;
                self.read_outputs(u, t + h)?;
            }
        }
        if coupling == Coupling::Jacobi {
            for i in 0..self.order.len() {
                self.do_step(self.order[i], t, h)?;
            }
            self.read_all(t + h)?;
        }
        Ok(())
    }

    /// The recorded values at `t` into `row` (time first).
    fn sample(
        &mut self,
        record: &[(usize, Vec<Gather>)],
        t: f64,
        row: &mut [f64],
    ) -> Result<(), MasterError> {
        row[0] = t;
        for (u, gathers) in record {
            self.units[*u].read(self.host, t, gathers, row, &mut self.scratch)?;
        }
        Ok(())
    }
}

fn index_of(names: &[&str], name: &str) -> Result<usize, MasterError> {
    names
        .iter()
        .position(|n| *n == name)
        .ok_or_else(|| MasterError::Unknown {
            what: "instance",
            name: name.to_owned(),
        })
}

/// An `(instance, variable)` pair of a connection.
type End<'s> = (&'s str, &'s str);

/// `"a.x -> b.y"` as `((a, x), (b, y))`.
fn parse_connection(spec: &str) -> Result<(End<'_>, End<'_>), MasterError> {
    let bad = || MasterError::Description(format!("connection '{spec}' is not 'a.x -> b.y'"));
    let (left, right) = spec.split_once("->").ok_or_else(bad)?;
    let left = left.trim().split_once('.').ok_or_else(bad)?;
    let right = right.trim().split_once('.').ok_or_else(bad)?;
    Ok((left, right))
}

/// The number of communication steps from start to stop.
fn steps(system: &System) -> Result<usize, MasterError> {
    let n = ((system.stop_time - system.start_time) / system.step).round();
    let end = system.start_time + n * system.step;
    let close = (end - system.stop_time).abs() <= 1e-12 * system.stop_time.abs().max(1.0);
    if !(system.step > 0.0 && n >= 0.0 && close) {
        return Err(MasterError::Description(
            "stop_time - start_time must be a multiple of step".into(),
        ));
    }
    Ok(n as usize)
}

/// Load every distinct archive of `system` not in `models` yet, each in its
/// own folder of `Unpack::Into`'s work folder or from the cache (several
/// systems of one process share their archives).
pub fn load_into(
    models: &mut HashMap<PathBuf, Model>,
    system: &System,
    unpack: Unpack,
) -> Result<(), MasterError> {
    for (_, path) in &system.fmus {
        if !models.contains_key(path) {
            let model = match unpack {
                Unpack::Into(work) => {
                    Model::open(path, Unpack::Into(&work.join(models.len().to_string())))
                }
                cached => Model::open(path, cached),
            }?;
            models.insert(path.clone(), model);
        }
    }
    Ok(())
}

/// Instantiate every FMU of `system` (logging off, as the fmpy master).
fn instantiate<'a>(
    system: &System,
    models: &'a HashMap<PathBuf, Model>,
    callbacks: &sys::fmi2CallbackFunctions,
) -> Result<Vec<Unit<'a>>, MasterError> {
    let mut units = Vec::new();
    for (name, path) in &system.fmus {
        let model = models.get(path).ok_or_else(|| MasterError::Load {
            path: path.clone(),
            reason: "not loaded".into(),
        })?;
        let uri = format!("file://{}/resources", model.fmu.directory().display());
        let instance = Instance::instantiate_with(
            &model.fmu.api,
            Some(name),
            sys::fmi2Type_fmi2CoSimulation,
            Some(&model.fmu.guid),
            Some(&uri),
            Some(callbacks),
            false,
        )
        .ok_or_else(|| MasterError::Call {
            fmu: name.clone(),
            call: "fmi2Instantiate",
            time: system.start_time,
            status: fmi2_testkit::ERROR,
            log: Vec::new(),
        })?;
        units.push(Unit {
            name: name.clone(),
            model,
            instance,
            signals: Vec::new(),
            sources: Vec::new(),
            outputs: Vec::new(),
            inputs: Vec::new(),
        });
    }
    Ok(units)
}

/// A `Samples` signal must hold a value at every communication point of
/// the run: its start and step are the system's.
fn check_samples(system: &System, name: &str, s: &Signal) -> Result<(), MasterError> {
    let Signal::Samples {
        start,
        step,
        values,
    } = s
    else {
        return Ok(());
    };
    let n = steps(system)?;
    if *start != system.start_time || *step != system.step || values.len() < n + 1 {
        return Err(MasterError::Description(format!(
            "signal {name}: {} samples from {start} every {step} s, the run needs {} from {} every {} s",
            values.len(),
            n + 1,
            system.start_time,
            system.step
        )));
    }
    Ok(())
}

/// Resolve the connections and signals of `system` onto `units`: the links,
/// and the sources table, sorted as the fmpy master sorts it.
fn wire(system: &System, units: &mut [Unit]) -> Result<(Vec<Link>, usize), MasterError> {
    let names: Vec<&str> = system.fmus.iter().map(|(n, _)| n.as_str()).collect();
    for (fmu, signals) in &system.signals {
        let u = index_of(&names, fmu)?;
        for (var, s) in signals {
            let v = units[u].model.variable(fmu, var)?;
            check_samples(system, &format!("{fmu}.{var}"), s)?;
            units[u].signals.push((var.clone(), v, s.clone()));
        }
    }
    let mut sources: Vec<(String, String)> = Vec::new();
    let mut wiring = Vec::new();
    for spec in &system.connections {
        let ((a, av), (b, bv)) = parse_connection(spec)?;
        let (src, dst) = (index_of(&names, a)?, index_of(&names, b)?);
        units[src].model.variable(a, av)?;
        let dst_var = units[dst].model.variable(b, bv)?;
        if !sources.iter().any(|(f, v)| f == a && v == av) {
            sources.push((a.to_owned(), av.to_owned()));
        }
        wiring.push(((a.to_owned(), av.to_owned()), dst, bv.to_owned(), dst_var));
    }
    sources.sort();
    let links = wiring
        .into_iter()
        .map(|(src, dst, dst_name, dst_var)| Link {
            source: sources.iter().position(|s| *s == src).unwrap_or(0),
            dst,
            dst_name,
            dst_var,
        })
        .collect();
    for (i, (fmu, var)) in sources.iter().enumerate() {
        let u = index_of(&names, fmu)?;
        units[u].sources.push(i);
        let v = units[u].model.variable(fmu, var)?;
        let mut g = gathers(fmu, &[v], &[i])?;
        match units[u].outputs.iter_mut().find(|o| o.kind == v.kind) {
            Some(o) => {
                o.vrs.push(v.vr);
                o.slots.push(i);
            }
            None => units[u].outputs.append(&mut g),
        }
    }
    Ok((links, sources.len()))
}

/// Run `system` on the loaded `models` and return its recording.
pub fn simulate(
    system: &System,
    models: &HashMap<PathBuf, Model>,
) -> Result<Recording, MasterError> {
    let n = steps(system)?;
    let host = Host::new();
    let callbacks = host.callbacks();
    let names: Vec<&str> = system.fmus.iter().map(|(n, _)| n.as_str()).collect();
    let mut units = instantiate(system, models, &callbacks)?;
    let (links, n_sources) = wire(system, &mut units)?;
    let order = system
        .order
        .iter()
        .map(|n| index_of(&names, n))
        .collect::<Result<Vec<_>, _>>()?;
    let mut by_name: Vec<usize> = (0..units.len()).collect();
    by_name.sort_by(|&a, &b| units[a].name.cmp(&units[b].name));
    let mut run = Run {
        host: &host,
        units,
        order,
        links,
        latest: vec![0.0; n_sources],
        seen: vec![false; n_sources],
        by_name,
        scratch: Scratch::default(),
    };
    let mut record = Vec::new();
    let mut columns = vec!["time".to_owned()];
    for (fmu, vars) in &system.record {
        let u = index_of(&names, fmu)?;
        let vs = vars
            .iter()
            .map(|v| run.units[u].model.variable(fmu, v))
            .collect::<Result<Vec<_>, _>>()?;
        let slots: Vec<usize> = (columns.len()..columns.len() + vs.len()).collect();
        record.push((u, gathers(fmu, &vs, &slots)?));
        columns.extend(vars.iter().map(|v| format!("{fmu}.{v}")));
    }
    let (t0, h) = (system.start_time, system.step);
    initialise(&mut run, system)?;
    for u in 0..run.units.len() {
        run.units[u].inputs = run.plan_inputs(u)?;
    }
    let width = columns.len();
    let mut rows = vec![0.0; (n + 1) * width];
    run.sample(&record, t0, &mut rows[..width])?;
    for k in 0..n {
        let t = t0 + k as f64 * h;
        run.step(system.coupling, t, h)?;
        let t_next = t0 + (k + 1) as f64 * h;
        run.sample(&record, t_next, &mut rows[(k + 1) * width..(k + 2) * width])?;
    }
    for u in &run.units {
        let status = u.instance.terminate();
        u.check(&host, "fmi2Terminate", t0 + n as f64 * h, status)?;
    }
    Ok(Recording { columns, rows })
}

/// Start values, `fmi2SetupExperiment`, `fmi2EnterInitializationMode`, one
/// pass per FMU propagating the connected values, `fmi2ExitInitializationMode`.
fn initialise(run: &mut Run, system: &System) -> Result<(), MasterError> {
    let t0 = system.start_time;
    for u in 0..run.units.len() {
        let unit = &run.units[u];
        let name = unit.name.as_str();
        if let Some((_, start)) = system.start_values.iter().find(|(f, _)| f == name) {
            let mut values = Vec::new();
            for (var, x) in start {
                let v = unit.model.variable(name, var)?;
                put(&mut values, var, v, Given::Json(x));
            }
            unit.set(run.host, t0, &values)?;
        }
        let status = unit.instance.setup(t0, Some(system.stop_time));
        unit.check(run.host, "fmi2SetupExperiment", t0, status)?;
        let status = unit.instance.enter_init();
        unit.check(run.host, "fmi2EnterInitializationMode", t0, status)?;
    }
    for _ in 0..run.units.len() {
        for i in 0..run.order.len() {
            let u = run.order[i];
            let values = run.initial_inputs(u, t0);
            if !values.is_empty() {
                run.units[u].set(run.host, t0, &values)?;
            }
            run.refresh(u, t0)?;
        }
    }
    for i in 0..run.order.len() {
        let unit = &run.units[run.order[i]];
        let status = unit.instance.exit_init();
        unit.check(run.host, "fmi2ExitInitializationMode", t0, status)?;
    }
    run.refresh_all(t0)
}

impl Recording {
    /// The recording as a NumPy `.npy` file (format 1.0): a structured
    /// array of `<f8` fields named after the columns, one element per row.
    pub fn to_npy(&self) -> Result<Vec<u8>, MasterError> {
        let mut fields = Vec::new();
        for c in &self.columns {
            if c.contains(['\'', '\\']) || !c.is_ascii() {
                return Err(MasterError::Description(format!("column name {c:?}")));
            }
            fields.push(format!("('{c}', '<f8')"));
        }
        let rows = self.rows.len() / self.columns.len().max(1);
        let mut header = format!(
            "{{'descr': [{}], 'fortran_order': False, 'shape': ({rows},), }}",
            fields.join(", ")
        );
        // Magic (6) + version (2) + length (2) + header, padded with
        // spaces to a multiple of 64 and ended by a newline.
        let total = (10 + header.len() + 1).div_ceil(64) * 64;
        header.push_str(&" ".repeat(total - 10 - header.len() - 1));
        header.push('\n');
        let len = u16::try_from(header.len())
            .map_err(|_| MasterError::Description("too many columns for .npy 1.0".into()))?;
        let mut out = Vec::with_capacity(total + 8 * self.rows.len());
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        for x in &self.rows {
            out.extend_from_slice(&x.to_le_bytes());
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::exchange::{as_boolean, as_string, truncated};
    use super::*;
    use serde_json::Value;

    #[test]
    fn variables_are_read_with_their_types() {
        let xml = r#"<fmiModelDescription><ModelVariables>
            <ScalarVariable name="z" valueReference="3" causality="output"><Real/></ScalarVariable>
            <ScalarVariable name="mode" valueReference="4"><Integer start="1"/></ScalarVariable>
            <ScalarVariable name="valid" valueReference="5"><Boolean/></ScalarVariable>
            <ScalarVariable name="file" valueReference="6"><String start="a&amp;b"/></ScalarVariable>
            <ScalarVariable name="kind" valueReference="7"><Enumeration declaredType="K"/></ScalarVariable>
            </ModelVariables></fmiModelDescription>"#;
        let v = variables(xml).unwrap_or_default();
        let kind = |n: &str| v.get(n).map(|x| (x.vr, x.kind));
        assert_eq!(kind("z"), Some((3, Kind::Real)));
        assert_eq!(kind("mode"), Some((4, Kind::Integer)));
        assert_eq!(kind("valid"), Some((5, Kind::Boolean)));
        assert_eq!(kind("file"), Some((6, Kind::String)));
        assert_eq!(kind("kind"), Some((7, Kind::Integer)));
    }

    #[test]
    fn the_npy_header_is_aligned_and_the_rows_follow() {
        let r = Recording {
            columns: vec!["time".into(), "plant.z".into()],
            rows: vec![0.0, 1.5, 0.01, -2.0],
        };
        let bytes = r.to_npy().unwrap_or_default();
        let len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
        assert_eq!((10 + len) % 64, 0);
        assert_eq!(bytes[10 + len - 1], b'\n');
        let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap_or("");
        assert!(header.contains("('plant.z', '<f8')") && header.contains("'shape': (2,)"));
        let last = &bytes[bytes.len() - 8..];
        assert_eq!(f64::from_le_bytes(last.try_into().unwrap_or([0; 8])), -2.0);
        let bad = Recording {
            columns: vec!["it's".into()],
            rows: vec![],
        };
        assert!(bad.to_npy().is_err());
    }

    #[test]
    fn python_conversions_are_kept() {
        assert_eq!(truncated(-2.7), Some(-2));
        assert_eq!(truncated(f64::NAN), None);
        assert_eq!(truncated(3e9), None);
        assert_eq!(as_boolean(&Given::Number(0.5)), Some(1));
        assert_eq!(as_string(&Given::Json(&Value::String("a\0b".into()))), None);
        let s = Signal::Cosine {
            amplitude: 0.2,
            omega: 1.5,
            phase: 0.7,
        };
        assert_eq!(s.at(3.0), 0.2 * (1.5f64 * 3.0 + 0.7).cos());
        let samples = Signal::Samples {
            start: 0.0,
            step: 0.01,
            values: vec![1.0, 2.0, 3.0],
        };
        assert_eq!(
            (samples.at(0.0), samples.at(0.02), samples.at(0.03)),
            (1.0, 3.0, 3.0)
        );
        assert!(parse_connection("a.x -> b.y").is_ok());
        assert!(parse_connection("a.x => b.y").is_err());
    }
}
