"""A literal SSP 1.0 reader for the tests (docs/interoperability.md), independent of every
master and of the project's writer: it resolves the parameter values a
SystemStructure description gives each component, by the standard's rules
read literally:

* a component starts from its FMU's start values (modelDescription.xml);
* its ``ssd:ParameterBindings`` are applied in document order, each inline
  (``ssd:ParameterValues/ssv:ParameterSet``) or from ``source`` (resolved
  against the archive root, where the .ssd files sit), a ``prefix`` is
  stripped from the parameter names it matches; a later binding takes
  priority over an earlier one (SSP 1.0, ParameterBindings);
* a parameter that the FMU does not have is an error, as is a binding on a
  system (this project writes none, so the reader does not guess their
  precedence).

Every .ssd and .ssv is validated against the SSP 1.0 schemas that fmpy
ships."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path, PurePosixPath

import fmpy
from lxml import etree

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD, "ssv": SSV}
SCHEMAS = Path(fmpy.__file__).parent / "ssp" / "schema"


def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(SCHEMAS / name)))


def validate(xml: bytes, kind: str) -> etree._Element:
    """Parse ``xml`` and validate it against the SSP 1.0 schema of ``kind``
    (``ssd`` or ``ssv``); raises with the schema's messages."""
    doc = etree.fromstring(xml)
    schema = _schema({"ssd": "SystemStructureDescription.xsd",
                      "ssv": "SystemStructureParameterValues.xsd"}[kind])
    if not schema.validate(doc):
        raise ValueError(f"{kind} not valid under SSP 1.0: {schema.error_log}")
    return doc


def _value(param) -> object:
    for tag, conv in (("Real", float), ("Integer", int),
                      ("Boolean", lambda v: v in ("true", "1")), ("String", str)):
        el = param.find(f"ssv:{tag}", NS)
        if el is not None:
            return conv(el.get("value"))
    raise ValueError(f"parameter {param.get('name')}: no value element")


def parameter_set(ps) -> dict[str, object]:
    """``{name: value}`` of an ``ssv:ParameterSet`` element."""
    return {p.get("name"): _value(p) for p in ps.findall("ssv:Parameters/ssv:Parameter", NS)}


def start_values(fmu_bytes: bytes) -> dict[str, object]:
    """Start values of an FMU's parameters (what the component starts from)."""
    with zipfile.ZipFile(io.BytesIO(fmu_bytes)) as z:
        md = etree.fromstring(z.read("modelDescription.xml"))
    values = {}
    for sv in md.iter("ScalarVariable"):
        if sv.get("causality") not in ("parameter", "input"):
            continue
        t = next(iter(sv))
        start = t.get("start")
        if start is None:
            continue
        conv = {"Real": float, "Integer": int, "Enumeration": int,
                "Boolean": lambda v: v in ("true", "1"), "String": str}[t.tag]
        values[sv.get("name")] = conv(start)
    return values


def resolve(archive: Path, ssd_name: str = "SystemStructure.ssd") -> dict[str, dict]:
    """``{component: {parameter: value}}`` that ``ssd_name`` in ``archive``
    gives each component under SSP 1.0's rules."""
    with zipfile.ZipFile(archive) as z:
        doc = validate(z.read(ssd_name), "ssd")
        base = PurePosixPath(ssd_name).parent
        if doc.find("ssd:System/ssd:ParameterBindings", NS) is not None:
            raise ValueError(f"{ssd_name}: system-level ParameterBindings are not handled")
        out = {}
        for comp in doc.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
            name = comp.get("name")
            values = start_values(z.read(str(base / comp.get("source"))))
            known = set(values)
            for binding in comp.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                if binding.get("source"):
                    ps = validate(z.read(str(base / binding.get("source"))), "ssv")
                else:
                    ps = binding.find("ssd:ParameterValues/ssv:ParameterSet", NS)
                prefix = binding.get("prefix", "")
                for pname, value in parameter_set(ps).items():
                    if not pname.startswith(prefix):
                        continue
                    pname = pname[len(prefix):]
                    if pname not in known:
                        raise ValueError(f"{ssd_name}: {name} has no parameter {pname}")
                    values[pname] = value  # later bindings take priority
            out[name] = values
        return out
