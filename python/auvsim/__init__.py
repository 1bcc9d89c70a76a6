"""auvsim: the project's co-simulation runner for the AUV FMUs.

It drives the packaged ``.fmu`` archives with fmpy's FMI 2.0 API
(``fmpy.fmi2.FMU2Slave``): a fixed-step master with Gauss-Seidel or Jacobi
coupling (:mod:`auvsim.master`), named scenarios (:mod:`auvsim.scenarios`),
metrics and plots. ``python -m auvsim --help`` lists the commands.
"""

from .master import CoSimulation, Connection, Fmu

__all__ = ["CoSimulation", "Connection", "Fmu"]
