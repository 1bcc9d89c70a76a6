"""System structure files generated from one :class:`~auvsim.scenarios.System`:

* an SSP 1.0 archive (``.ssp``): ``SystemStructure.ssd`` with both FMUs under
  ``resources/``, every output and every connected input as a connector (an
  unconnected input is left out: fmpy.ssp would drive every input connector,
  0 when nothing is connected to it), the connections, the
  units (read from the FMUs' own modelDescription.xml), one ParameterBinding
  per component (the default set), the communication step as the
  annotations libcosim and OMSimulator read; every further parameter set as
  a variant ``<set>.ssd`` beside it, and every set as a stand-alone
  ``resources/<set>.ssv`` (docs/interoperability.md: how each tool picks one);
* an OSP-IS configuration directory (``OspSystemStructure.xml``, the FMUs and
  one ``<model>_OspModelDescription.xml`` per FMU with variable groups) for
  OSP libcosim;
* a container FMU (``AuvClosedLoop.fmu``, fmu-manipulation-toolbox's
  fmucontainer) holding both FMUs, for masters that take a single FMU;
* the third-party RemusVehicle FMU (PythonFMU), built from
  ``python/thirdparty/RemusVehicle.py``.

The XML is built with lxml's element API, never by string concatenation.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fmpy import read_model_description
from lxml import etree

if TYPE_CHECKING:
    from .scenarios import System

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NSMAP = {"ssd": SSD, "ssc": SSC, "ssv": SSV}


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _number(x: float) -> str:
    return repr(float(x))


def _base_unit_attributes(unit: Any) -> dict[str, str]:
    bu = unit.baseUnit
    attrs = {}
    for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
        v = getattr(bu, k, 0) if bu is not None else 0
        if v:
            attrs[k] = str(v)
    if bu is not None and bu.factor not in (None, 1.0):
        attrs["factor"] = _number(bu.factor)
    if bu is not None and bu.offset not in (None, 0.0):
        attrs["offset"] = _number(bu.offset)
    return attrs


#: Namespaces of the step-size annotations (the prefixes are part of the
#: contract: libcosim, Ecos and OMSimulator 3.0 match the prefixed names
#: literally, docs/interoperability.md).
OSP_ANNOTATIONS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OMS_ANNOTATIONS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"


def _bindings(comp: etree._Element, md: Any, inst: str, set_name: str,
              values: Mapping[str, float]) -> None:
    """The component's one ``ssd:ParameterBindings`` with one inline set."""
    if not values:
        return
    variables = {v.name: v for v in md.modelVariables}
    pb = etree.SubElement(comp, _q(SSD, "ParameterBindings"))
    binding = etree.SubElement(pb, _q(SSD, "ParameterBinding"))
    pv = etree.SubElement(binding, _q(SSD, "ParameterValues"))
    ps = etree.SubElement(pv, _q(SSV, "ParameterSet"), version="1.0", name=set_name)
    params = etree.SubElement(ps, _q(SSV, "Parameters"))
    for var, value in values.items():
        if variables[var].type != "Real":
            raise ValueError(f"{inst}.{var}: only Real parameter values are written")
        p = etree.SubElement(params, _q(SSV, "Parameter"), name=var)
        etree.SubElement(p, _q(SSV, "Real"), value=_number(value))


def _step_annotation(parent: etree._Element, annotation_type: str) -> etree._Element:
    """``<ssd:Annotations><ssc:Annotation type=...>`` under ``parent``."""
    annotations = etree.SubElement(parent, _q(SSD, "Annotations"))
    return etree.SubElement(annotations, _q(SSC, "Annotation"), type=annotation_type)


def ssd_document(system: System, name: str, set_name: str,
                 values: Mapping[str, Mapping[str, float]], stop_time: float, step: float,
                 fmu_dir: str = "resources", variant: str | None = None) -> etree._Element:
    """One SystemStructure description: ``values`` maps an instance to
    ``{variable: value}`` and is written as each component's only
    ParameterBinding (a set named ``set_name``), so that SSP 1.0's rule
    (every binding applies, later ones take priority) and every tool's own
    rule give the same values. Only Real values are written (Ecos' SSP
    reader mis-reads Integer and Boolean parameter values). The
    communication step travels as the annotations libcosim
    (``osp:FixedStepAlgorithm``) and OMSimulator 3.0 (``oms:FixedStepMaster``)
    read. ``variant`` names the description (OMSimulator selects variants
    by it); the ``ssd:System`` is ``name`` in every variant."""
    mds = {n: read_model_description(str(p)) for n, p in system.fmus.items()}
    # The annotation namespaces are declared on the root: libcosim reads an
    # xmlns attribute on osp:Algorithm as an algorithm named "<xmlattr>".
    root = etree.Element(_q(SSD, "SystemStructureDescription"),
                         nsmap={**NSMAP, "osp": OSP_ANNOTATIONS, "oms": OMS_ANNOTATIONS},
                         version="1.0", name=variant or name)
    sysel = etree.SubElement(root, _q(SSD, "System"), name=name)
    elements = etree.SubElement(sysel, _q(SSD, "Elements"))
    used_units = {}
    connected = set()
    for spec in system.connections:
        right = spec.split("->")[1].strip()
        connected.add(tuple(right.split(".", 1)))
    for inst, path in system.fmus.items():
        md = mds[inst]
        comp = etree.SubElement(elements, _q(SSD, "Component"), name=inst,
                                type="application/x-fmu-sharedlibrary",
                                source=f"{fmu_dir}/{Path(path).name}")
        connectors = etree.SubElement(comp, _q(SSD, "Connectors"))
        for v in md.modelVariables:
            if v.causality not in ("input", "output"):
                continue
            if v.causality == "input" and (inst, v.name) not in connected:
                continue
            con = etree.SubElement(connectors, _q(SSD, "Connector"), name=v.name,
                                   kind=v.causality)
            t = etree.SubElement(con, _q(SSC, v.type))
            if v.type == "Real" and v.unit:
                t.set("unit", v.unit)
                used_units[v.unit] = next(u for u in md.unitDefinitions if u.name == v.unit)
        _bindings(comp, md, inst, set_name, values.get(inst, {}))
    conns = etree.SubElement(sysel, _q(SSD, "Connections"))
    for spec in system.connections:
        left, right = (x.strip() for x in spec.split("->"))
        a, av = left.split(".", 1)
        b, bv = right.split(".", 1)
        etree.SubElement(conns, _q(SSD, "Connection"), startElement=a, startConnector=av,
                         endElement=b, endConnector=bv)
    oms = etree.SubElement(_step_annotation(sysel, "org.openmodelica"),
                           f"{{{OMS_ANNOTATIONS}}}Annotations")
    info = etree.SubElement(oms, f"{{{OMS_ANNOTATIONS}}}SimulationInformation")
    etree.SubElement(info, f"{{{OMS_ANNOTATIONS}}}FixedStepMaster", description="oms-ma",
                     stepSize=_number(step))
    if used_units:
        units = etree.SubElement(root, _q(SSD, "Units"))
        for uname in sorted(used_units):
            u = etree.SubElement(units, _q(SSC, "Unit"), name=uname)
            etree.SubElement(u, _q(SSC, "BaseUnit"), **_base_unit_attributes(used_units[uname]))
    experiment = etree.SubElement(root, _q(SSD, "DefaultExperiment"), startTime="0.0",
                                  stopTime=_number(stop_time))
    algorithm = etree.SubElement(_step_annotation(experiment, "com.opensimulationplatform"),
                                 f"{{{OSP_ANNOTATIONS}}}Algorithm")
    etree.SubElement(algorithm, f"{{{OSP_ANNOTATIONS}}}FixedStepAlgorithm",
                     baseStepSize=_number(step))
    return root


def variant_name(name: str, set_name: str) -> str:
    """The name of a variant description: an identifier (OMSimulator uses
    it as a model name, where ``.`` separates names)."""
    return f"{name}_" + "".join(c if c.isalnum() else "_" for c in set_name)


def ssv_document(set_name: str, values: Mapping[str, Mapping[str, float]]) -> etree._Element:
    """A stand-alone SSP 1.0 parameter set with the instance-qualified
    names (``plant.Z_wdot``), as ``fmpy.ssp.simulate_ssp(parameter_set=)``
    takes it; no SystemStructure description references it."""
    ps = etree.Element(_q(SSV, "ParameterSet"), nsmap={"ssv": SSV}, version="1.0",
                       name=set_name)
    params = etree.SubElement(ps, _q(SSV, "Parameters"))
    for inst, vals in values.items():
        for var, value in vals.items():
            p = etree.SubElement(params, _q(SSV, "Parameter"), name=f"{inst}.{var}")
            etree.SubElement(p, _q(SSV, "Real"), value=_number(value))
    return ps


def _xml(root: etree._Element) -> bytes:
    data: bytes = etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    return data


def write_ssp(system: System, path: Path, name: str,
              parameter_sets: Mapping[str, Mapping[str, Mapping[str, float]]], stop_time: float,
              step: float) -> Path:
    """Write the ``.ssp`` archive: ``SystemStructure.ssd`` with the first of
    ``parameter_sets`` (the default system), one variant ``<set>.ssd`` per
    further set (the same system with that set), ``resources/<set>.ssv`` for
    every set (instance-qualified names) and the FMUs under ``resources/``."""
    sets = list(parameter_sets.items())
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for k, (set_name, values) in enumerate(sets):
            ssd_name = "SystemStructure.ssd" if k == 0 else f"{set_name}.ssd"
            variant = None if k == 0 else variant_name(name, set_name)
            z.writestr(ssd_name, _xml(ssd_document(system, name, set_name, values, stop_time,
                                                   step, variant=variant)))
            z.writestr(f"resources/{set_name}.ssv", _xml(ssv_document(set_name, values)))
        for fmu in system.fmus.values():
            z.write(fmu, f"resources/{Path(fmu).name}")
    return path


def variant_directory(ssp: Path, variant: str, directory: Path) -> Path:
    """Unpack ``ssp`` into ``directory`` with the variant ``<variant>.ssd``
    as its ``SystemStructure.ssd``: for tools that read only that file
    (Ecos; libcosim takes the variant's path directly)."""
    directory.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(ssp) as z:
        z.extractall(directory)
    chosen = directory / f"{variant}.ssd"
    if not chosen.exists():
        raise FileNotFoundError(f"{ssp} has no variant {variant}.ssd")
    shutil.copyfile(chosen, directory / "SystemStructure.ssd")
    return directory


def copy_fmus(system: System, directory: Path) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    for fmu in system.fmus.values():
        shutil.copy2(fmu, directory / Path(fmu).name)


OSP_SYSTEM = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
OSP_MODEL = "https://open-simulation-platform.com/OspModelDescription/1.0.0"

#: OSP-IS 1.0 variable-group type of a variable, by its FMI unit, in the
#: order the OSP-IS schema lists the group elements.
OSP_GROUP_BY_UNIT = {
    "N": "Force",
    "m/s": "LinearVelocity",
    "m": "LinearDisplacement",
    "rad": "AngularDisplacement",
}


def osp_model_description(md: Any, names: list[str]) -> etree._Element:
    """``<modelName>_OspModelDescription.xml``: one single-variable group per
    connected variable, named like the variable, typed by its unit."""
    variables = {v.name: v for v in md.modelVariables}
    root = etree.Element(f"{{{OSP_MODEL}}}OspModelDescription", nsmap={None: OSP_MODEL},
                         version="1.0")
    groups = etree.SubElement(root, f"{{{OSP_MODEL}}}VariableGroups")
    order = list(OSP_GROUP_BY_UNIT.values())
    typed = []
    for name in names:
        unit = variables[name].unit
        if unit not in OSP_GROUP_BY_UNIT:
            raise ValueError(f"{md.modelName}.{name}: no OSP-IS group for unit '{unit}'")
        typed.append((order.index(OSP_GROUP_BY_UNIT[unit]), name, unit))
    for _, name, unit in sorted(typed):
        g = etree.SubElement(groups, f"{{{OSP_MODEL}}}{OSP_GROUP_BY_UNIT[unit]}", name=name)
        etree.SubElement(g, f"{{{OSP_MODEL}}}Variable", ref=name, unit=unit)
    return root


def write_osp(system: System, directory: Path, initial_values: Mapping[str, Mapping[str, Any]], step: float,
              stop_time: float) -> Path:
    """An OSP-IS configuration directory for libcosim: the FMUs,
    ``OspSystemStructure.xml`` (initial values, fixed-step algorithm,
    ``VariableGroupConnection`` s) and the OspModelDescription files."""
    copy_fmus(system, directory)
    mds = {n: read_model_description(str(p)) for n, p in system.fmus.items()}
    variables = {n: {v.name: v for v in md.modelVariables} for n, md in mds.items()}
    root = etree.Element(f"{{{OSP_SYSTEM}}}OspSystemStructure", nsmap={None: OSP_SYSTEM},
                         version="0.1")
    for tag, text in (("StartTime", "0.0"), ("EndTime", _number(stop_time)),
                      ("BaseStepSize", _number(step)), ("Algorithm", "fixedStep")):
        etree.SubElement(root, f"{{{OSP_SYSTEM}}}{tag}").text = text
    sims = etree.SubElement(root, f"{{{OSP_SYSTEM}}}Simulators")
    for inst, path in system.fmus.items():
        sim = etree.SubElement(sims, f"{{{OSP_SYSTEM}}}Simulator", name=inst,
                               source=Path(path).name, stepSize=_number(step))
        values = initial_values.get(inst, {})
        if values:
            ivs = etree.SubElement(sim, f"{{{OSP_SYSTEM}}}InitialValues")
            for var, value in values.items():
                iv = etree.SubElement(ivs, f"{{{OSP_SYSTEM}}}InitialValue", variable=var)
                kind = variables[inst][var].type
                to_text: dict[str, Callable[[Any], str]] = {
                    "Real": _number, "Integer": lambda x: str(int(x)),
                    "Boolean": lambda x: "true" if x else "false"}
                text = to_text[kind](value)
                etree.SubElement(iv, f"{{{OSP_SYSTEM}}}{kind}", value=text)
    conns = etree.SubElement(root, f"{{{OSP_SYSTEM}}}Connections")
    grouped: dict[str, list[str]] = {n: [] for n in system.fmus}
    for spec in system.connections:
        left, right = (x.strip() for x in spec.split("->"))
        a, av = left.split(".", 1)
        b, bv = right.split(".", 1)
        if variables[a][av].unit in OSP_GROUP_BY_UNIT and variables[b][bv].unit in OSP_GROUP_BY_UNIT:
            c = etree.SubElement(conns, f"{{{OSP_SYSTEM}}}VariableGroupConnection")
            etree.SubElement(c, f"{{{OSP_SYSTEM}}}VariableGroup", simulator=a, name=av)
            etree.SubElement(c, f"{{{OSP_SYSTEM}}}VariableGroup", simulator=b, name=bv)
            grouped[a].append(av)
            grouped[b].append(bv)
        else:
            c = etree.SubElement(conns, f"{{{OSP_SYSTEM}}}VariableConnection")
            etree.SubElement(c, f"{{{OSP_SYSTEM}}}Variable", simulator=a, name=av)
            etree.SubElement(c, f"{{{OSP_SYSTEM}}}Variable", simulator=b, name=bv)
    config = directory / "OspSystemStructure.xml"
    config.write_bytes(etree.tostring(root, xml_declaration=True, encoding="UTF-8",
                                      pretty_print=True))
    for inst, names in grouped.items():
        if names:
            md = mds[inst]
            doc = osp_model_description(md, sorted(set(names)))
            (directory / f"{md.modelName}_OspModelDescription.xml").write_bytes(
                etree.tostring(doc, xml_declaration=True, encoding="UTF-8", pretty_print=True))
    return directory


def _start_text(value: object) -> str:
    """A start value as fmucontainer's configuration spells it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def write_container(system: System, path: Path, expose_inputs: dict[str, str],
                    expose_outputs: list[str], step: float) -> Path:
    """The closed loop packed as one FMU with fmu-manipulation-toolbox's
    ``fmucontainer`` (it validates in fmpy; fmpy 0.3.32's own container
    writer leaves the guid and ModelStructure empty and mis-numbers value
    references). ``expose_inputs`` maps container names to ``"fmu.var"``,
    ``expose_outputs`` lists ``"fmu.var"`` (exposed under ``var``).

    The container couples Jacobi-style. Its first FMU is initialised with
    zeros in its link inputs, so FMUs are listed sources first (the plant,
    whose outputs depend only on parameters, before the controller)."""
    import json
    import tempfile

    order = sorted(system.fmus, key=lambda n: 0 if n == "plant" else 1)
    fname = {n: Path(p).name for n, p in system.fmus.items()}
    links = []
    for spec in system.connections:
        left, right = (x.strip() for x in spec.split("->"))
        a, av = left.split(".", 1)
        b, bv = right.split(".", 1)
        links.append([fname[a], av, fname[b], bv])
    config = {
        "name": path.name,
        "step_size": step,
        "auto_link": False, "auto_input": False, "auto_output": False,
        "auto_parameter": False, "sequential": False,
        "fmu": [fname[n] for n in order],
        "link": links,
        "input": [[name, fname[t.split(".")[0]], t.split(".", 1)[1]]
                  for name, t in expose_inputs.items()],
        "output": [[fname[o.split(".")[0]], o.split(".", 1)[1], o.split(".", 1)[1]]
                   for o in expose_outputs],
        # The system's start values (e.g. the controller's ideal_sensors)
        # travel with the container.
        "start": [[fname[n], var, _start_text(value)]
                  for n, values in system.start_values.items() for var, value in values.items()],
    }
    fmucontainer = Path(sys.executable).with_name("fmucontainer")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        copy_fmus(system, work)
        (work / "container.json").write_text(json.dumps(config, indent=2))
        run = subprocess.run([str(fmucontainer), "-fmu-directory", str(work), "-container",
                              str(work / "container.json")], capture_output=True, text=True)
        built = work / path.name
        if run.returncode != 0 or not built.exists():
            raise RuntimeError(f"fmucontainer failed:\n{run.stdout}\n{run.stderr}")
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(built), path)
    return path


def _pythonfmu(script: Path, out: Path, extra: Sequence[Path] = ()) -> Path:
    """``pythonfmu build`` of ``script`` (with ``extra`` project files) into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    pythonfmu = Path(sys.executable).with_name("pythonfmu")
    # The script is imported at build time: its own folder and the project's
    # python/ (for auvsim.reference) on the path.
    root = Path(__file__).resolve().parents[2] / "python"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(script.parent), str(root)])}
    run = subprocess.run([str(pythonfmu), "build", "-f", str(script), "-d", str(out),
                          "--no-external-tool", *map(str, extra)], capture_output=True, text=True,
                         env=env)
    if run.returncode != 0:
        raise RuntimeError(f"pythonfmu build failed:\n{run.stdout}\n{run.stderr}")
    return out / f"{script.stem}.fmu"


def build_third_party(out: Path) -> Path:
    """Build the PythonFMUs RemusVehicle (a plant) and EchoSounder (an
    altimeter) into ``out``; returns the plant's path."""
    root = Path(__file__).resolve().parents[2] / "python"
    _pythonfmu(root / "thirdparty" / "EchoSounder.py", out)
    return _pythonfmu(root / "thirdparty" / "RemusVehicle.py", out)


def build_baseline(out: Path) -> Path:
    """Build the PythonFMU AuvBaseline (the textbook controllers of
    python/baseline) into ``out``, with the independent plant model it
    linearises as a resource."""
    root = Path(__file__).resolve().parents[2] / "python"
    return _pythonfmu(root / "baseline" / "AuvBaseline.py", out,
                      [root / "baseline" / "baseline_control.py", root / "auvsim" / "reference.py"])
