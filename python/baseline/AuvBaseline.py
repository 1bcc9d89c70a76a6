"""AuvBaseline: the textbook depth controllers of :mod:`baseline_control`
(an LQG with the fin rate as its input, optionally with wave states, and a
PID cascade) as a PythonFMU with AuvController's variable names, so that the
project's runner drives it exactly as it drives AuvController.

Inputs: ``u``, ``z`` (measured), ``theta_meas``, ``q_meas`` (used with
``use_attitude_sensor``), ``u_ref``, ``z_ref``. Outputs: ``F_P``, ``delta``
and the estimates ``w_hat``, ``q_hat``, ``theta_hat``, ``z_hat``, ``z_d``.
Parameters: ``design`` (0: LQG, 1: LQG with wave states at 1 and 1.5
rad/s, 2: PID cascade), ``use_attitude_sensor`` and the sensor description
under AuvDepthSensor's names (``sigma_z``, ``resolution_z``, ``rate_z``,
``latency_z``, ... for ``z``, ``u``, ``theta``, ``q``).

The controller is discrete at the communication step: ``do_step(t, h)``
reads the inputs set for ``t`` and outputs the commands for ``[t, t + h]``
(no direct feedthrough), as AuvController does.

Build: ``pythonfmu build -f python/baseline/AuvBaseline.py
python/baseline/baseline_control.py python/auvsim/reference.py`` (done by
``python -m auvsim export``).
"""

import math
import uuid
from xml.etree.ElementTree import SubElement

from pythonfmu import DefaultExperiment, Boolean, Fmi2Causality, Fmi2Variability, Integer, Real, Fmi2Slave

import baseline_control as bc

#: Sensor settings, AuvDepthSensor's defaults (and its AHRS channels).
SENSOR_DEFAULTS = {
    "sigma_z": 0.01, "resolution_z": 0.01, "rate_z": 10.0, "latency_z": 0.05,
    "sigma_u": 0.005, "resolution_u": 0.001, "rate_u": 5.0, "latency_u": 0.1,
    "sigma_theta": math.radians(0.1), "resolution_theta": 0.0, "rate_theta": 50.0,
    "latency_theta": 0.0,
    "sigma_q": math.radians(0.05), "resolution_q": 0.0, "rate_q": 50.0, "latency_q": 0.0,
}
OUTPUTS = ("F_P", "delta", "w_hat", "q_hat", "theta_hat", "z_hat", "z_d")


class AuvBaseline(Fmi2Slave):
    author = "AUV FMU project"
    description = ("Textbook AUV depth controllers for comparison: LQG (fin rate as input, "
                   "delayed-measurement Kalman filter), LQG with wave states, PID cascade")

    #: The loop's 90 s at the 10 ms communication step it is designed for.
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=90.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # A fixed GUID: pythonfmu draws a new one on every build otherwise.
        self.guid = uuid.UUID("3c0f6a2e-9b7d-4d61-8f0e-5a4b2c1d9e70")
        self.u, self.z, self.theta_meas, self.q_meas = 1.0, 0.0, 0.0, 0.0
        self.u_ref, self.z_ref = 2.0, 20.0
        for name in OUTPUTS:
            setattr(self, name, 0.0)
        self.design = 1
        self.use_attitude_sensor = False
        for name, value in SENSOR_DEFAULTS.items():
            setattr(self, name, value)
        for name in ("u", "z", "theta_meas", "q_meas", "u_ref", "z_ref"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in OUTPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        self.register_variable(Integer("design", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed))
        self.register_variable(Boolean("use_attitude_sensor", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed))
        for name in SENSOR_DEFAULTS:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        self._ctl = None

    def to_xml(self, model_options=None):
        # pythonfmu writes no InitialUnknowns; the outputs are calculated.
        root = super().to_xml(model_options or {})
        structure = root.find("ModelStructure")
        for unknown in structure.find("Outputs"):
            unknown.set("dependencies", "")
        initial = SubElement(structure, "InitialUnknowns")
        for index, v in enumerate(self.vars.values(), start=1):
            if v.causality == Fmi2Causality.output:
                SubElement(initial, "Unknown", attrib={"index": str(index)})
        return root

    def _channel(self, name, row):
        return bc.Channel(row, *(getattr(self, f"{k}_{name}")
                                 for k in ("sigma", "resolution", "rate", "latency")))

    def _settings(self, h):
        import numpy as np
        return bc.Settings(
            h=h, u_ref=self.u_ref,
            depth=self._channel("z", np.array([0, 0, 0, 1.0])),
            theta=self._channel("theta", np.array([0, 0, 1.0, 0])),
            q=self._channel("q", np.array([0, 1.0, 0, 0])),
            use_attitude_sensor=bool(self.use_attitude_sensor),
            disturbance=bc.design_disturbance(self.design))

    def do_step(self, current_time, step_size):
        if self._ctl is None:
            s = self._settings(step_size)
            self._ctl = bc.make(self.design, s, self.z, self.u, current_time)
        c = self._ctl
        f_p, delta = c.step(current_time, self.u, self.z, self.theta_meas, self.q_meas,
                            self.z_ref)
        x = c.kf.x
        w0, th0, _, _ = c.trim
        self.F_P, self.delta = f_p, delta
        self.w_hat, self.q_hat, self.theta_hat, self.z_hat = x[0] + w0, x[1], x[2] + th0, x[3]
        self.z_d = c.shaper.x[0]
        return all(math.isfinite(v) for v in (f_p, delta))
