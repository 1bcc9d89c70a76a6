"""Named scenarios. Each builds a :class:`~auvsim.master.CoSimulation` from
the packaged FMUs and says what to record and plot.

Closed loop (docs/controller.md §12): AuvController -> AuvPlant -> AuvController, coupled
Gauss-Seidel with the controller first, 10 ms communication step:

* ``nominal``: the paper's Figures 2-5 (u_d = 2 m/s, z_d = 20 m, from
  u0 = 1 m/s at the surface);
* ``disturbed``: Z_H = 0.3 sin t, M_P = 0.2 cos 1.5t (Figures 6-8);
* ``hydro-0.8``, ``hydro-1.2``: disturbances and every hydrodynamic
  coefficient of the plant scaled, the controller keeping nominal values;
* ``all-0.8``, ``all-1.2``: disturbances and every plant parameter scaled;
* ``depth-profile``: a smooth dive to 20 m, hold, climb to 10 m, given with
  its derivatives (reference shaping off), 130 s;
* ``paper-no-lookahead``, ``paper-reaching-law``: the paper's printed forms
  (look-ahead l = 0; reaching term divided by F Phi, with every parameter x0.8
  and the speed loop of the sampled sensors);
* ``third-party-plant``: the controller driving RemusVehicle, a PythonFMU
  plant with other variable and parameter names;
* ``vehicle-ideal``, ``vehicle-thruster``, ``vehicle-sensor``,
  ``vehicle-realistic``, ``vehicle-ahrs``: four FMUs (controller -> AuvThruster -> plant ->
  AuvDepthSensor -> controller) with ideal devices (equal to ``disturbed``),
  the thruster's lag and limits, the sensor's noise, resolution, sampling and
  latency, both, and both with the controller using the sensor's AHRS
  channels (docs/devices.md, docs/controller.md §13), all with the controller's default parameters
  (which describe the default AuvDepthSensor; ``ideal_sensors`` where the
  sensor is ideal);
* ``baseline-lqg``, ``baseline-lqg-wave``, ``baseline-pid``,
  ``baseline-lqg-wave-ahrs``: the same realistic vehicle with the textbook
  AuvBaseline controller (python/baseline) in place of AuvController.

Plant alone (docs/plant-model.md): ``plant-trim``, ``plant-fin-step``, ``plant-disturbed``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy.typing as npt

from . import reference as ref
from .master import Constant, CoSimulation, Cosine, Fmu, Signal, Sine

PLANT_STATES = ["u", "w", "q", "theta", "z", "x"]
CONTROLLER_OUTPUTS = ["F_P", "delta", "w_hat", "q_hat", "theta_hat", "z_dot_hat", "z_d", "e_u",
                      "funnel_u", "e_z", "funnel_z", "funnel_breaches"]

#: The paper's setting for the controller: exact measurements at every
#: communication point (its defaults describe the default AuvDepthSensor).
PAPER_SENSORS = {"ideal_sensors": True}

#: The same as Real parameters (a channel with every setting 0 is exact at
#: every communication point, which is what ``ideal_sensors`` means): for
#: SSP parameter sets, which carry Real values only.
PAPER_SENSOR_REALS = {f"{k}_{c}": 0.0 for c in ("z", "u")
                      for k in ("sigma", "resolution", "rate", "latency")}

#: The closed loop: commands to the plant, measurements (and, for an AUV
#: with an attitude sensor, theta and q) to the controller.
LOOP = [
    "controller.F_P -> plant.F_P",
    "controller.delta -> plant.delta",
    "plant.u -> controller.u",
    "plant.z -> controller.z",
    "plant.theta -> controller.theta_meas",
    "plant.q -> controller.q_meas",
]


#: The four-FMU vehicle (docs/devices.md): the controller's force demand through
#: the thruster, the plant's depth and speed through the sensor; the fin is
#: connected directly (the plant's own optional limits apply), see
#: docs/devices.md. Stepped in this order (Gauss-Seidel): each FMU sees the
#: outputs its predecessor has just computed.
VEHICLE_LOOP = [
    "controller.F_P -> thruster.F_demand",
    "plant.u -> thruster.u",
    "thruster.thrust -> plant.F_P",
    "controller.delta -> plant.delta",
    "plant.z -> sensor.z_true",
    "plant.u -> sensor.u_true",
    "plant.theta -> sensor.theta_true",
    "plant.q -> sensor.q_true",
    "sensor.z_meas -> controller.z",
    "sensor.u_meas -> controller.u",
    "sensor.theta_meas -> controller.theta_meas",
    "sensor.q_meas -> controller.q_meas",
]
VEHICLE_ORDER = ["controller", "thruster", "plant", "sensor"]
THRUSTER_OUTPUTS = ["thrust", "rpm", "rpm_cmd"]
SENSOR_OUTPUTS = ["z_meas", "u_meas", "theta_meas", "q_meas"]

#: Ideal devices: the four-FMU loop then equals the two-FMU loop bit for bit.
IDEAL_DEVICES = {"thruster": {"ideal": True}, "sensor": {"ideal": True}}

#: What the textbook baseline (python/baseline/AuvBaseline.py) outputs.
BASELINE_OUTPUTS = ["F_P", "delta", "w_hat", "q_hat", "theta_hat", "z_hat", "z_d"]

#: The baseline archive (built by ``python -m auvsim export``) and its designs.
BASELINE_FMU = "baseline/AuvBaseline.fmu"
BASELINE_DESIGNS = {"lqg": 0, "lqg-wave": 1, "pid": 2}

@dataclass
class System:
    """A co-simulation described independently of any master: FMU archives
    by instance name, connections ``"a.x -> b.y"``, start values, input
    signals (functions of time, sampled at each communication point),
    variables to record, and the Gauss-Seidel order."""
    fmus: dict[str, Path]
    connections: list[str]
    order: list[str]
    start_values: dict[str, dict[str, Any]]
    signals: dict[str, dict[str, Signal]]
    record: dict[str, list[str]]

    def run(self, stop_time: float, step: float, coupling: str = "gauss-seidel",
            master: str = "fmpy") -> npt.NDArray[Any]:
        """Run with the project's fmpy master (``master="fmpy"``) or its
        native twin (``"native"``, ``auvsim.native``: the same FMI calls, the
        same recording, without Python in the loop); returns the recorded
        array."""
        if master == "native":
            from . import native
            return native.run(self, stop_time, step, coupling)
        if master != "fmpy":
            raise ValueError(f"unknown master '{master}' (fmpy or native)")
        sim = CoSimulation({n: Fmu(p, n) for n, p in self.fmus.items()}, self.connections,
                           order=self.order, coupling=coupling)
        try:
            return sim.run(stop_time, step, self.start_values, self.signals, self.record)
        finally:
            sim.close()


@dataclass
class Scenario:
    name: str
    description: str
    stop_time: float
    build: Callable[[Path], System]
    plots: list[str] = field(default_factory=list)
    step: float = 0.01
    closed_loop: bool = False
    #: Final depth reference for the step-response metrics (None: a trajectory).
    z_target: float | None = 20.0
    #: Column renames applied to the result (a third-party plant's names to
    #: the ``plant.*`` names the metrics and plots use).
    aliases: dict[str, str] = field(default_factory=dict)
    #: A bottom-following run (docs/guidance.md): its altitude metrics, with the
    #: horizontal window ``(x0, x1)`` of the slope metrics if any.
    bottom: bool = False
    window_x: tuple[float, float] | None = None
    #: ... or the time window (an echo outage and what follows it).
    window_t: tuple[float, float] | None = None

    def run(self, dist: Path, coupling: str = "gauss-seidel", master: str = "fmpy") -> npt.NDArray[Any]:
        """Build and run (``master``: ``System.run``'s); returns the recorded
        array with ``aliases`` applied."""
        data = self.build(dist).run(self.stop_time, self.step, coupling, master)
        if not self.aliases:
            return data
        assert data.dtype.names is not None  # a structured recording
        names = tuple(self.aliases.get(n, n) for n in data.dtype.names)
        out = data.copy()
        out.dtype.names = names
        return out


def paper_disturbances() -> dict[str, Signal]:
    return {"Z_H": Sine(0.3), "M_P": Cosine(0.2, 1.5)}


def scaled_plant(factor: float, which: str) -> dict[str, float]:
    """Start values that scale the plant's Table 1 parameters: ``which`` is
    ``"hydro"`` (the X_*, Z_*, M_* coefficients, added masses included) or
    ``"all"`` (every Table 1 parameter)."""
    names = [n for n in ref.TABLE1 if which == "all" or n[0] in "XZM"]
    return {n: factor * ref.TABLE1[n] for n in names}


def profile(t: float) -> tuple[float, float, float]:
    """Smooth (C2) depth profile: 0 -> 20 m from 0 to 50 s, hold, 20 -> 10 m
    from 80 to 105 s, hold; quintic smoothstep, peak rate 0.75 m/s. Returns
    (z, z', z'')."""
    def leg(t: float, t0: float, dur: float, z0: float, z1: float) -> tuple[float, float, float]:
        tau = min(max((t - t0) / dur, 0.0), 1.0)
        dz = z1 - z0
        s = tau ** 3 * (10 - 15 * tau + 6 * tau * tau)
        s1 = 30 * tau ** 2 * (1 - tau) ** 2
        s2 = 60 * tau * (1 - tau) * (1 - 2 * tau)
        return z0 + dz * s, dz * s1 / dur, dz * s2 / dur ** 2
    return leg(t, 0.0, 50.0, 0.0, 20.0) if t < 80.0 else leg(t, 80.0, 25.0, 20.0, 10.0)


def _closed_loop(plant_start: Mapping[str, Any] | None = None,
                 controller_start: Mapping[str, Any] | None = None, disturbed: bool = False,
                 depth_profile: bool = False) -> Callable[[Path], System]:
    def build(dist: Path) -> System:
        fmus = {"controller": dist / "AuvController.fmu", "plant": dist / "AuvPlant.fmu"}
        signals: dict[str, dict[str, Signal]] = {"controller": {"u_ref": Constant(2.0)}}
        if depth_profile:
            signals["controller"].update({
                "z_ref": lambda t: profile(t)[0],
                "z_ref_dot": lambda t: profile(t)[1],
                "z_ref_ddot": lambda t: profile(t)[2],
            })
        else:
            signals["controller"]["z_ref"] = Constant(20.0)
        if disturbed:
            signals["plant"] = paper_disturbances()
        start = {"plant": dict(plant_start or {}),
                 "controller": {**PAPER_SENSORS, **(controller_start or {})}}
        if depth_profile:
            start["controller"]["shape_reference"] = False
        record = {"plant": PLANT_STATES + ["Z_H", "M_P"],
                  "controller": CONTROLLER_OUTPUTS + ["u_ref", "z_ref"]}
        return System(fmus, LOOP, ["controller", "plant"], start, signals, record)
    return build


def _vehicle(devices: Mapping[str, Mapping[str, Any]],
             controller_start: Mapping[str, Any] | None = None,
             plant_start: Mapping[str, Any] | None = None, disturbed: bool = True,
             controller: str = "AuvController.fmu") -> Callable[[Path], System]:
    """The four-FMU loop with the paper's references; ``devices`` holds the
    thruster's and the sensor's start values; ``controller`` is the
    controller archive in ``dist/`` (AuvController, or the baseline)."""
    def build(dist: Path) -> System:
        fmus = {"controller": dist / controller, "thruster": dist / "AuvThruster.fmu",
                "plant": dist / "AuvPlant.fmu", "sensor": dist / "AuvDepthSensor.fmu"}
        signals: dict[str, dict[str, Signal]] = {
            "controller": {"u_ref": Constant(2.0), "z_ref": Constant(20.0)}}
        if disturbed:
            signals["plant"] = paper_disturbances()
        start = {"controller": dict(controller_start or {}), "plant": dict(plant_start or {}),
                 "thruster": dict(devices.get("thruster", {})),
                 "sensor": dict(devices.get("sensor", {}))}
        outputs = CONTROLLER_OUTPUTS if controller == "AuvController.fmu" else BASELINE_OUTPUTS
        record = {"plant": PLANT_STATES + ["F_P", "Z_H", "M_P"],
                  "controller": outputs + ["u_ref", "z_ref", "u", "z"],
                  "thruster": THRUSTER_OUTPUTS + ["F_demand"], "sensor": SENSOR_OUTPUTS}
        return System(fmus, VEHICLE_LOOP, VEHICLE_ORDER, start, signals, record)
    return build


#: The six-FMU bottom follower (docs/guidance.md): AuvSonar -> AuvGuidance ->
#: AuvController -> AuvThruster -> AuvPlant -> (AuvDepthSensor, AuvSonar).
#: The guidance takes the measured depth from the sensor and the pitch and
#: speed estimates from the controller; the controller tracks the
#: guidance's z_ref with its derivatives (shape_reference = false).
BOTTOM_LOOP = VEHICLE_LOOP + [
    "plant.x -> sonar.x",
    "plant.z -> sonar.z",
    "plant.theta -> sonar.theta",
    "sonar.range_down -> guidance.range_down",
    "sonar.valid_down -> guidance.valid_down",
    "sonar.range_forward -> guidance.range_forward",
    "sonar.valid_forward -> guidance.valid_forward",
    "sensor.z_meas -> guidance.z",
    "controller.theta_hat -> guidance.theta",
    "controller.u_hat -> guidance.u",
    "guidance.z_ref -> controller.z_ref",
    "guidance.z_ref_dot -> controller.z_ref_dot",
    "guidance.z_ref_ddot -> controller.z_ref_ddot",
]
#: The same with an altimeter that has no valid flags: the guidance knows a
#: missing echo by the range alone (range_valid_min/max).
BOTTOM_LOOP_NO_FLAGS = [c for c in BOTTOM_LOOP if ".valid_" not in c]
BOTTOM_ORDER = ["sonar", "guidance", "controller", "thruster", "plant", "sensor"]
SONAR_OUTPUTS = ["range_down", "valid_down", "range_forward", "valid_forward", "altitude_true"]
GUIDANCE_OUTPUTS = ["z_ref", "z_ref_dot", "z_ref_ddot", "seabed_depth_hat", "seabed_slope_hat",
                    "altitude_hat", "mode"]
DEG_RAD = math.pi / 180.0


def _bottom(sonar: Mapping[str, Any] | None = None, guidance: Mapping[str, Any] | None = None,
            controller: Mapping[str, Any] | None = None,
            flags: bool = True) -> Callable[[Path], System]:
    """The six-FMU vehicle over a seabed: the paper's disturbances, the
    realistic sensor and thruster, u_ref = 2 m/s; ``sonar``, ``guidance``,
    ``controller`` are start values (the controller always tracks the
    guidance's reference as given)."""
    def build(dist: Path) -> System:
        fmus = {"sonar": dist / "AuvSonar.fmu", "guidance": dist / "AuvGuidance.fmu",
                "controller": dist / "AuvController.fmu", "thruster": dist / "AuvThruster.fmu",
                "plant": dist / "AuvPlant.fmu", "sensor": dist / "AuvDepthSensor.fmu"}
        signals: dict[str, dict[str, Signal]] = {"controller": {"u_ref": Constant(2.0)},
                                                 "plant": paper_disturbances()}
        start = {"sonar": dict(sonar or {}), "guidance": dict(guidance or {}),
                 "controller": {"shape_reference": False, **(controller or {})},
                 "thruster": {}, "plant": {}, "sensor": {}}
        record = {"plant": PLANT_STATES, "controller": CONTROLLER_OUTPUTS + ["z_ref"],
                  "sonar": SONAR_OUTPUTS, "guidance": GUIDANCE_OUTPUTS,
                  "sensor": ["z_meas"]}
        loop = BOTTOM_LOOP if flags else BOTTOM_LOOP_NO_FLAGS
        return System(fmus, loop, BOTTOM_ORDER, start, signals, record)
    return build


#: EchoSounder (python/thirdparty), a third-party single-beam altimeter with
#: other names and conventions (no valid flag, 0 for no echo): mapped onto
#: AuvGuidance by this connection table, the guidance without its forward
#: beam. The rest of the six-FMU loop is as in BOTTOM_LOOP.
ALTIMETER_CONNECTIONS = [
    "plant.x -> altimeter.pos_north",
    "plant.z -> altimeter.pos_down",
    "plant.theta -> altimeter.pitch_rad",
    "altimeter.altitude_m -> guidance.range_down",
]
ALTIMETER_PARAMETERS = {"ramp_start": 100.0, "ramp_slope_deg": 10.0}


def _bottom_third_party(dist: Path) -> System:
    """The six-FMU loop with EchoSounder feeding the guidance; AuvSonar stays
    in the loop over the same seabed, ideal and unconnected, as the
    independent truth (``sonar.altitude_true``) the metrics use."""
    truth = {"ideal": True, "seabed_profile": 1, "seabed_x0": 100.0, "seabed_length": 1000.0,
             "seabed_slope": 10.0 * DEG_RAD}
    base = _bottom(truth, {"use_forward": False, "half_width_down": 0.0})(dist)
    fmus = {"altimeter": dist / "thirdparty" / "EchoSounder.fmu", **base.fmus}
    loop = ALTIMETER_CONNECTIONS + [c for c in BOTTOM_LOOP if not c.startswith("sonar.")]
    start = {"altimeter": dict(ALTIMETER_PARAMETERS), **base.start_values}
    record = {"altimeter": ["altitude_m"], **base.record}
    return System(fmus, loop, ["altimeter", *base.order], start, base.signals, record)


#: Seabeds of the bottom-following scenarios (AuvSonar start values).
SEABED_RAMP_UP = {"seabed_profile": 1, "seabed_x0": 100.0, "seabed_length": 100.0,
                  "seabed_slope": 10.0 * DEG_RAD}
SEABED_RAMP_DOWN = {**SEABED_RAMP_UP, "seabed_slope": -10.0 * DEG_RAD}
SEABED_SEAMOUNT = {"seabed_profile": 4, "seabed_x0": 130.0, "seabed_length": 60.0,
                   "seabed_height": 8.0}
SEABED_STEP = {"seabed_profile": 3, "seabed_x0": 120.0, "seabed_height": 3.0}
SEABED_RAMP_FILE = {"seabed_profile": 1, "seabed_x0": 50.0, "seabed_length": 60.0,
                    "seabed_slope": 10.0 * DEG_RAD}


#: A DVL's fore and aft Janus beams as AuvSonar's two beams (and the
#: guidance's): 30 deg aft and forward of the body's z axis, 2 deg
#: half-width. Its port and starboard beams see the seabed across the track,
#: which a two-dimensional seabed profile does not have: they would give the
#: depth under the vehicle, as a downward beam does.
DVL_BEAMS = {"angle_down": -30.0 * DEG_RAD, "angle_forward": 30.0 * DEG_RAD,
             "half_width_down": 2.0 * DEG_RAD, "half_width_forward": 2.0 * DEG_RAD}


def _trim_2ms() -> dict[str, float]:
    w, th, d, fp = ref.level_trim(2.0, ref.params())
    return {"w": w, "theta": th, "delta": d, "F_P": fp}


def _plant_open_loop(fin: Callable[[float], float] | None = None,
                     disturbed: bool = False) -> Callable[[Path], System]:
    def build(dist: Path) -> System:
        trim = _trim_2ms()
        delta = fin or (lambda t: trim["delta"])
        signals: dict[str, dict[str, Signal]] = {"plant": {"F_P": Constant(trim["F_P"]),
                                                           "delta": delta}}
        if disturbed:
            signals["plant"].update(paper_disturbances())
        start = {"plant": {"u0": 2.0, "w0": trim["w"], "theta0": trim["theta"], "z0": 20.0}}
        record = {"plant": PLANT_STATES + ["F_P", "delta", "Z_H", "M_P"]}
        return System({"plant": dist / "AuvPlant.fmu"}, [], ["plant"], start, signals, record)
    return build


#: How AuvController is paired with the third-party RemusVehicle FMU
#: (PythonFMU, other names): the connection table ...
THIRD_PARTY_CONNECTIONS = [
    "controller.F_P -> vehicle.propeller_force",
    "controller.delta -> vehicle.elevator_angle",
    "vehicle.forward_speed -> controller.u",
    "vehicle.depth -> controller.z",
]

#: ... and the parameter table: controller internal-model parameter <-
#: vehicle parameter (the vehicle's values configure the controller).
THIRD_PARTY_PARAMETERS = {
    "W": "weight_N", "B": "buoyancy_N", "m": "mass_kg", "Iyy": "inertia_yy",
    "xG": "cg_x", "zG": "cg_z", "xB": "cb_x", "zB": "cb_z",
    "X_qq": "Xqq", "X_udot": "Xudot", "X_wq": "Xwq", "X_qdelta": "Xqde", "X_ww": "Xww",
    "X_wdelta": "Xwde", "X_deltadelta": "Xdede", "X_uabsu": "Xuu",
    "Z_qdot": "Zqdot", "Z_wdot": "Zwdot", "Z_uq": "Zuq", "Z_uw": "Zuw", "Z_uudelta": "Zuude",
    "Z_wabsw": "Zww", "Z_qabsq": "Zqq",
    "M_qdot": "Mqdot", "M_wdot": "Mwdot", "M_uq": "Muq", "M_uw": "Muw", "M_uudelta": "Muude",
    "M_wabsw": "Mww", "M_qabsq": "Mqq",
}

#: The vehicle's outputs under the names the metrics and plots use.
THIRD_PARTY_ALIASES = {
    "vehicle.forward_speed": "plant.u", "vehicle.heave_speed": "plant.w",
    "vehicle.pitch_rate": "plant.q", "vehicle.pitch_angle": "plant.theta",
    "vehicle.depth": "plant.z", "vehicle.north": "plant.x",
}


def third_party_system(controller: Path, vehicle: Path) -> System:
    """AuvController driving the RemusVehicle FMU at ``vehicle``: the
    connection table, the controller's internal model configured from the
    vehicle's own parameter start values, u_ref = 2 m/s, z_ref = 20 m."""
    from fmpy import read_model_description
    starts = {v.name: float(v.start) for v in read_model_description(str(vehicle)).modelVariables
              if v.causality == "parameter"}
    controller_start = {**PAPER_SENSORS,
                        **{ours: starts[theirs] for ours, theirs in THIRD_PARTY_PARAMETERS.items()}}
    record = {"vehicle": [k.split(".", 1)[1] for k in THIRD_PARTY_ALIASES],
              "controller": CONTROLLER_OUTPUTS + ["u_ref", "z_ref"]}
    return System({"controller": controller, "vehicle": vehicle},
                  THIRD_PARTY_CONNECTIONS, ["controller", "vehicle"],
                  {"controller": controller_start, "vehicle": {}},
                  {"controller": {"u_ref": Constant(2.0), "z_ref": Constant(20.0)}}, record)


def _third_party(dist: Path) -> System:
    vehicle = dist / "thirdparty" / "RemusVehicle.fmu"
    if not vehicle.exists():
        raise FileNotFoundError(f"{vehicle} is missing: run `python -m auvsim export` first")
    return third_party_system(dist / "AuvController.fmu", vehicle)


_TRIM: dict[str, float] = {}


def _fin_step(t: float) -> float:
    d0 = _TRIM.setdefault("delta", _trim_2ms()["delta"])
    return d0 + (math.radians(1.0) if t >= 1.0 else 0.0)


#: The depth funnel of the first design (the default until the Monte-Carlo
#: campaign widened it): the paper's reaching law is compared with the
#: robust one against it (docs/controller.md section 5).
TIGHT_DEPTH_FUNNEL = {"gamma0_z": 0.07, "gamma_inf_z": 0.03, "a0_z": 0.1}
#: The speed loop as slow as with sampled sensors (k_u_exact = k_u): the
#: long acceleration while the depth loop dives in which the printed
#: reaching law shows that it has no robustness bound (docs/controller.md
#: §5; with the paper's fast transient it survives these cases).
SLOW_SPEED = {"k_u_exact": 0.1}

LOOP_PLOTS = ["speed", "depth", "states", "controls", "funnels"]
BOTTOM_PLOTS = ["profile", "altitude", "controls"]

SCENARIOS: dict[str, Scenario] = {
    s.name: s for s in [
        Scenario("nominal", "Closed loop, ideal model (paper Fig. 2-5): u_d = 2 m/s, z_d = 20 m",
                 90.0, _closed_loop(), LOOP_PLOTS, closed_loop=True),
        Scenario("disturbed", "Closed loop with Z_H = 0.3 sin t, M_P = 0.2 cos 1.5t",
                 90.0, _closed_loop(disturbed=True), LOOP_PLOTS, closed_loop=True),
        Scenario("hydro-0.8", "Disturbances, plant hydrodynamic coefficients x0.8 (Fig. 6-8)",
                 90.0, _closed_loop(scaled_plant(0.8, "hydro"), disturbed=True), LOOP_PLOTS,
                 closed_loop=True),
        Scenario("hydro-1.2", "Disturbances, plant hydrodynamic coefficients x1.2",
                 90.0, _closed_loop(scaled_plant(1.2, "hydro"), disturbed=True), LOOP_PLOTS,
                 closed_loop=True),
        Scenario("all-0.8", "Disturbances, every plant parameter x0.8",
                 90.0, _closed_loop(scaled_plant(0.8, "all"), disturbed=True), LOOP_PLOTS,
                 closed_loop=True),
        Scenario("all-1.2", "Disturbances, every plant parameter x1.2",
                 90.0, _closed_loop(scaled_plant(1.2, "all"), disturbed=True), LOOP_PLOTS,
                 closed_loop=True),
        Scenario("depth-profile", "Smooth dive to 20 m, hold, climb to 10 m (z_ref with derivatives)",
                 130.0, _closed_loop(depth_profile=True), LOOP_PLOTS, closed_loop=True,
                 z_target=None),
        Scenario("paper-no-lookahead", "Paper's depth output y = z (look-ahead l = 0): "
                 "non-minimum phase, diverges", 6.0,
                 _closed_loop(controller_start={"lookahead": 0.0}), LOOP_PLOTS, closed_loop=True),
        Scenario("paper-reaching-law", "Paper's reaching law (divided by F Phi), disturbances, "
                 "every parameter x0.8, tight depth funnel, the speed loop of the sampled "
                 "sensors (k_u_exact = 0.1): the depth error reaches its funnel boundary", 90.0,
                 _closed_loop(scaled_plant(0.8, "all"),
                              {"reaching_law": 0, **TIGHT_DEPTH_FUNNEL, **SLOW_SPEED},
                              disturbed=True),
                 LOOP_PLOTS, closed_loop=True),
        Scenario("third-party-plant", "AuvController driving RemusVehicle, a PythonFMU plant "
                 "with other variable and parameter names, mapped by tables", 90.0,
                 _third_party, LOOP_PLOTS, closed_loop=True, aliases=THIRD_PARTY_ALIASES),
        Scenario("vehicle-ideal", "Four FMUs, ideal thruster and sensor, disturbances: "
                 "equals `disturbed` bit for bit", 90.0, _vehicle(IDEAL_DEVICES, PAPER_SENSORS),
                 LOOP_PLOTS + ["devices"], closed_loop=True),
        Scenario("vehicle-thruster", "Four FMUs: thruster lag and limits, ideal sensor, "
                 "disturbances", 90.0, _vehicle({"sensor": {"ideal": True}}, PAPER_SENSORS),
                 LOOP_PLOTS + ["devices"], closed_loop=True),
        Scenario("vehicle-sensor", "Four FMUs: realistic sensor (noise, resolution, 10/5 Hz, "
                 "latency), ideal thruster, disturbances, default controller", 90.0,
                 _vehicle({"thruster": {"ideal": True}}), LOOP_PLOTS + ["devices"],
                 closed_loop=True),
        Scenario("vehicle-realistic", "Four FMUs: thruster lag and realistic sensor, "
                 "disturbances, default controller", 90.0, _vehicle({}),
                 LOOP_PLOTS + ["devices"], closed_loop=True),
        Scenario("vehicle-ahrs", "Four FMUs: thruster lag and realistic sensor, the "
                 "controller also using the sensor's AHRS (pitch, pitch rate), disturbances",
                 90.0, _vehicle({}, {"use_attitude_sensor": True}), LOOP_PLOTS + ["devices"],
                 closed_loop=True),
        *[Scenario(f"baseline-{name}", f"Four FMUs: the realistic vehicle with the textbook "
                   f"baseline controller AuvBaseline (design {name})", 90.0,
                   _vehicle({}, {"design": design}, controller=BASELINE_FMU),
                   ["speed", "depth", "controls"], closed_loop=True)
          for name, design in BASELINE_DESIGNS.items()],
        Scenario("baseline-lqg-wave-ahrs", "Four FMUs: the realistic vehicle with AuvBaseline's "
                 "LQG with wave states, using the AHRS", 90.0,
                 _vehicle({}, {"design": 1, "use_attitude_sensor": True},
                          controller=BASELINE_FMU),
                 ["speed", "depth", "controls"], closed_loop=True),
        *[Scenario(name, description, stop, build, BOTTOM_PLOTS, bottom=True,
                   window_x=window if name.startswith("bottom-ramp") or "third" in name
                   else None,
                   window_t=window if "outage" in name or "no-echo" in name else None)
          for name, description, stop, build, window in [
              ("bottom-flat", "Six FMUs, bottom following at 5 m over a flat seabed at 25 m, "
               "default sonar, guidance and controller (depth-only)", 90.0, _bottom(), None),
              ("bottom-flat-ahrs", "Six FMUs over the flat seabed, the controller also using "
               "the sensor's AHRS", 90.0, _bottom(controller={"use_attitude_sensor": True}),
               None),
              ("bottom-ramp-up", "Six FMUs: a 10 deg slope rising over x = 100-200 m", 110.0,
               _bottom(SEABED_RAMP_UP), (120.0, 200.0)),
              ("bottom-ramp-down", "Six FMUs: a 10 deg slope falling over x = 100-200 m", 110.0,
               _bottom(SEABED_RAMP_DOWN), (120.0, 200.0)),
              ("bottom-seamount", "Six FMUs: a seamount 8 m high, 60 m wide at x = 130 m", 110.0,
               _bottom(SEABED_SEAMOUNT), None),
              ("bottom-seamount-no-preview", "The seamount without the forward beam", 110.0,
               _bottom(SEABED_SEAMOUNT, {"use_forward": False}), None),
              ("bottom-step", "Six FMUs: a 3 m step up (a wall) at x = 120 m", 100.0,
               _bottom(SEABED_STEP), None),
              ("bottom-step-no-preview", "The step without the forward beam", 100.0,
               _bottom(SEABED_STEP, {"use_forward": False}), None),
              ("bottom-outage-5s", "Flat seabed, no echo from 60 to 65 s: the guidance holds "
               "the depth", 90.0, _bottom({"outage_start": 60.0, "outage_duration": 5.0}),
               (60.0, 70.0)),
              ("bottom-outage-20s", "Flat seabed, no echo from 60 to 80 s (timeout 10 s): the "
               "guidance climbs to its safe depth", 100.0,
               _bottom({"outage_start": 60.0, "outage_duration": 20.0}), (60.0, 70.0)),
              ("bottom-spikes", "Flat seabed, 5 % multipath spikes of 1-2 m", 90.0,
               _bottom({"spike_probability": 0.05}), None),
              ("bottom-file", "The seabed of resources/ramp10.csv in AuvSonar (equals the "
               "built-in ramp of bottom-file-builtin)", 90.0,
               _bottom({"seabed_profile": 5, "seabed_file": "ramp10.csv"}), None),
              ("bottom-file-builtin", "The built-in ramp that ramp10.csv describes", 90.0,
               _bottom(SEABED_RAMP_FILE), None),
              ("bottom-third-party-altimeter", "Six FMUs with EchoSounder, a third-party "
               "PythonFMU altimeter (one beam, other names, 0 for no echo) in AuvSonar's place, "
               "mapped by a connection table, over a 10 deg ramp from x = 100 m", 110.0,
               _bottom_third_party, (120.0, 200.0)),
              ("bottom-no-echo-max", "Flat seabed, 5 s outage, an altimeter without valid "
               "flags reporting range_max for no echo (equals bottom-outage-5s)", 90.0,
               _bottom({"outage_start": 60.0, "outage_duration": 5.0, "no_echo": 1},
                       flags=False), (60.0, 70.0)),
              ("bottom-single-beam-max-range", "One downward beam, no valid flag, range_max "
               "for no echo (a single-beam echo sounder's other convention) over the "
               "seamount, a 5 s outage at 60 s", 110.0,
               _bottom({**SEABED_SEAMOUNT, "outage_start": 60.0, "outage_duration": 5.0,
                        "no_echo": 1}, {"use_forward": False}, flags=False), None),
              ("bottom-dvl", "A DVL's fore and aft Janus beams (30 deg, 2 deg half-width) "
               "as the altitude source over the seamount (AuvSonar and AuvGuidance set alike)",
               110.0, _bottom({**SEABED_SEAMOUNT, **DVL_BEAMS}, DVL_BEAMS), None),
          ]],
        Scenario("plant-trim",
                 "AuvPlant alone at the u = 2 m/s level-flight trim (z = 20 m), trim inputs "
                 "held: an exact equilibrium of eq. (1) stays put.",
                 30.0, _plant_open_loop(), ["plant-states"]),
        Scenario("plant-fin-step",
                 "AuvPlant alone from trim, fin angle +1 deg at t = 1 s: the open-loop pitch "
                 "mode (+0.83 1/s) diverges, which is why the vehicle needs a depth controller.",
                 6.0, _plant_open_loop(fin=_fin_step), ["plant-states"]),
        Scenario("plant-disturbed",
                 "AuvPlant alone from trim with the paper's disturbances Z_H = 0.3 sin t, "
                 "M_P = 0.2 cos 1.5t and trim inputs: open-loop drift.",
                 20.0, _plant_open_loop(disturbed=True), ["plant-states"]),
    ]
}


#: Parameter sets written into the SSP archive. The first is applied by
#: libcosim by default; Ecos applies one by name; fmpy.ssp ignores them (and
#: gets the same nominal values from the FMUs' start values). SSP 1.0 has no
#: signal sources, so the disturbances of the robustness scenarios are not
#: part of the archive.
SSP_PARAMETER_SETS = {
    "nominal": {"controller": {"u_ref": 2.0, "z_ref": 20.0, **PAPER_SENSOR_REALS},
                "plant": {"u0": 1.0}},
    "hydro-0.8": {"controller": {"u_ref": 2.0, "z_ref": 20.0, **PAPER_SENSOR_REALS},
                  "plant": {"u0": 1.0, **scaled_plant(0.8, "hydro")}},
}

#: Parameter sets of the four-FMU archive (dist/AuvVehicle.ssp), Real values
#: only (see SSP_PARAMETER_SETS): the default devices, and the sensor with
#: every setting 0 (its outputs then equal its inputs bit for bit).
#: Every component lists its bindings in set order and libcosim applies each
#: component's first binding, so the default set names the sensor's
#: defaults explicitly.
#: In ``sensor-off`` the controller is told so through the same settings
#: (all 0: exact measurements at every communication point, which is what
#: its ``ideal_sensors`` switch means too).
_SENSOR_OFF = {f"{k}_{c}": 0.0 for c in ("z", "u", "theta", "q")
               for k in ("sigma", "resolution", "rate", "latency")}
_SENSOR_DEFAULTS = {"sigma_z": 0.01, "resolution_z": 0.01, "rate_z": 10.0, "latency_z": 0.05,
                    "sigma_u": 0.005, "resolution_u": 0.001, "rate_u": 5.0, "latency_u": 0.1}
VEHICLE_SSP_PARAMETER_SETS = {
    "realistic": {"controller": {"u_ref": 2.0, "z_ref": 20.0, **_SENSOR_DEFAULTS},
                  "plant": {"u0": 1.0}, "sensor": _SENSOR_DEFAULTS},
    "sensor-off": {"controller": {"u_ref": 2.0, "z_ref": 20.0, **_SENSOR_OFF},
                   "plant": {"u0": 1.0}, "sensor": _SENSOR_OFF},
}

#: The six-FMU bottom follower as files (dist/AuvBottomFollower.ssp,
#: dist/osp-bottom/): the loop without the valid flags (AuvSonar reports 0
#: for no echo, which the guidance reads as no echo), so that every
#: connection and every parameter value is a Real; the controller tracks the
#: guidance's reference as given through shaper_bandwidth = 0 (its Real way
#: of saying shape_reference = false). ``flat``: the default seabed;
#: ``outage``: no echo from 60 to 65 s.
BOTTOM_SSP_PARAMETER_SETS = {
    "flat": {"controller": {"u_ref": 2.0, "shaper_bandwidth": 0.0}, "plant": {"u0": 1.0},
             "sonar": {"seabed_depth": 25.0}},
    "outage": {"controller": {"u_ref": 2.0, "shaper_bandwidth": 0.0}, "plant": {"u0": 1.0},
               "sonar": {"seabed_depth": 25.0, "outage_start": 60.0, "outage_duration": 5.0}},
}


def bottom_file_system(dist: Path) -> System:
    """The system the bottom-follower files describe (no disturbances: SSP
    1.0 has no signal sources)."""
    system = _bottom(flags=False, controller={"shaper_bandwidth": 0.0})(dist)
    system.start_values["controller"].pop("shape_reference")
    system.signals.pop("plant")
    return system


#: The single-beam bottom follower as a file (dist/AuvEchoSounderFollower.ssp):
#: EchoSounder (python/thirdparty) in AuvSonar's place, mapped by
#: ALTIMETER_CONNECTIONS, the guidance with one narrow beam, Real values
#: only; ``ramp``: the 10 deg ramp of bottom-third-party-altimeter.
ECHO_SOUNDER_SSP_PARAMETER_SETS = {
    "ramp": {"controller": {"u_ref": 2.0, "shaper_bandwidth": 0.0}, "plant": {"u0": 1.0},
             "altimeter": dict(ALTIMETER_PARAMETERS),
             "guidance": {"half_width_down": 0.0}},
}


def echo_sounder_file_system(dist: Path, altimeter: Path | None = None) -> System:
    """The system dist/AuvEchoSounderFollower.ssp describes: EchoSounder,
    AuvGuidance (one beam: ``use_forward`` is a Boolean, so the forward
    input is left at 0, which is no echo), AuvController, AuvThruster,
    AuvPlant, AuvDepthSensor, no disturbances (SSP 1.0 has no signal
    sources); ``altimeter``: the EchoSounder archive (default
    ``dist/thirdparty/EchoSounder.fmu``)."""
    base = _bottom(flags=False, controller={"shaper_bandwidth": 0.0})(dist)
    fmus = {"altimeter": altimeter or dist / "thirdparty" / "EchoSounder.fmu",
            **{k: v for k, v in base.fmus.items() if k != "sonar"}}
    loop = ALTIMETER_CONNECTIONS + [c for c in BOTTOM_LOOP_NO_FLAGS if "sonar." not in c]
    start = {"altimeter": dict(ALTIMETER_PARAMETERS),
             **{k: v for k, v in base.start_values.items() if k != "sonar"}}
    start["controller"].pop("shape_reference")
    start["guidance"] = {"half_width_down": 0.0}
    record = {k: v for k, v in base.record.items() if k != "sonar"}
    record["altimeter"] = ["altitude_m"]
    return System(fmus, loop, ["altimeter", *[o for o in base.order if o != "sonar"]], start,
                  {}, record)


#: What the container FMU (dist/AuvClosedLoop.fmu) exposes.
CONTAINER_INPUTS = {"u_ref": "controller.u_ref", "z_ref": "controller.z_ref",
                    "plant_u0": "plant.u0", "plant_z0": "plant.z0"}
CONTAINER_OUTPUTS = [f"plant.{s}" for s in PLANT_STATES] + [
    f"controller.{n}" for n in ("F_P", "delta", "w_hat", "q_hat", "theta_hat", "z_dot_hat",
                                "z_d", "e_u", "funnel_u", "e_z", "funnel_z")]
