"""Every SSP archive the project writes, read by a literal SSP 1.0 reader
(tests/ssp10.py: every binding applied in order, later ones win),
independent of any master (docs/interoperability.md): the default system resolves to the
nominal values, each variant to its own set; the step size travels in the
annotations each tool reads; every .ssd and .ssv is schema-valid."""

import zipfile

import pytest
from lxml import etree

import ssp10
from auvsim import reference as ref
from auvsim.scenarios import SSP_PARAMETER_SETS, VEHICLE_SSP_PARAMETER_SETS

ARCHIVES = {"AuvClosedLoop.ssp": SSP_PARAMETER_SETS, "AuvVehicle.ssp": VEHICLE_SSP_PARAMETER_SETS}
HYDRO = [k for k in ref.TABLE1 if k[:2] in ("X_", "Z_", "M_")]


def _ssd_name(k: int, set_name: str) -> str:
    return "SystemStructure.ssd" if k == 0 else f"{set_name}.ssd"


@pytest.mark.parametrize("archive", ARCHIVES)
def test_archive_holds_one_description_per_set_and_nothing_else(exported, archive):
    sets = ARCHIVES[archive]
    with zipfile.ZipFile(exported / archive) as z:
        names = set(z.namelist())
    ssds = {n for n in names if n.endswith(".ssd")}
    assert ssds == {_ssd_name(k, s) for k, s in enumerate(sets)}
    assert {n for n in names if n.endswith(".ssv")} == {f"resources/{s}.ssv" for s in sets}


@pytest.mark.parametrize("archive", ARCHIVES)
def test_every_description_resolves_to_its_own_set_under_ssp10(exported, archive):
    """Resolved values = the FMU's start values with the set applied; each
    component has at most one binding, so no set shadows another."""
    for k, (set_name, values) in enumerate(ARCHIVES[archive].items()):
        resolved = ssp10.resolve(exported / archive, _ssd_name(k, set_name))
        with zipfile.ZipFile(exported / archive) as z:
            doc = etree.fromstring(z.read(_ssd_name(k, set_name)))
        for comp in doc.iterfind("ssd:System/ssd:Elements/ssd:Component", ssp10.NS):
            assert len(comp.findall("ssd:ParameterBindings/ssd:ParameterBinding",
                                    ssp10.NS)) <= 1, comp.get("name")
        for inst, vals in values.items():
            for var, value in vals.items():
                assert resolved[inst][var] == value, (archive, set_name, inst, var)


def test_closed_loop_default_is_table1_and_its_variant_is_hydro_x08(exported):
    """Against Table 1 itself (auvsim.reference): the default description
    gives the plant every Table 1 value and the controller the paper's
    references and exact measurements; `hydro-0.8.ssd` scales exactly the
    hydrodynamic coefficients by 0.8."""
    path = exported / "AuvClosedLoop.ssp"
    nominal, hydro = ssp10.resolve(path), ssp10.resolve(path, "hydro-0.8.ssd")
    for name, value in ref.TABLE1.items():
        assert nominal["plant"][name] == pytest.approx(value, rel=1e-12), name
        scale = 0.8 if name in HYDRO else 1.0
        assert hydro["plant"][name] == pytest.approx(scale * value, rel=1e-12), name
    for r in (nominal, hydro):
        assert (r["controller"]["u_ref"], r["controller"]["z_ref"]) == (2.0, 20.0)
        assert r["controller"]["sigma_z"] == 0.0 and r["plant"]["u0"] == 1.0


def test_vehicle_default_is_the_default_sensor_and_its_variant_the_sensor_off(exported):
    path = exported / "AuvVehicle.ssp"
    default, off = ssp10.resolve(path), ssp10.resolve(path, "sensor-off.ssd")
    fmu_defaults = ssp10.start_values(zipfile.ZipFile(path).read("resources/AuvDepthSensor.fmu"))
    for name in ("sigma_z", "resolution_z", "rate_z", "latency_z", "sigma_u", "rate_u"):
        assert default["sensor"][name] == fmu_defaults[name] > 0.0, name
        assert off["sensor"][name] == 0.0 and off["controller"][name] == 0.0, name


def test_the_reader_lets_a_later_binding_win(exported, tmp_path):
    """The reader on the layout docs/interoperability.md describes (two sets on one component):
    the later one wins, so the old archives ran their alternative sets."""
    path = exported / "AuvClosedLoop.ssp"
    with zipfile.ZipFile(path) as z:
        default = etree.fromstring(z.read("SystemStructure.ssd"))
        variant = etree.fromstring(z.read("hydro-0.8.ssd"))
    xpath = "ssd:System/ssd:Elements/ssd:Component[@name='plant']/ssd:ParameterBindings"
    default.find(xpath, ssp10.NS).append(
        variant.find(xpath + "/ssd:ParameterBinding", ssp10.NS))
    both = tmp_path / "two-bindings.ssp"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(both, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "SystemStructure.ssd":
                data = etree.tostring(default, xml_declaration=True, encoding="UTF-8")
            dst.writestr(item, data)
    z_wdot = ssp10.resolve(both)["plant"]["Z_wdot"]
    assert z_wdot == pytest.approx(0.8 * ref.TABLE1["Z_wdot"], rel=1e-12)


@pytest.mark.parametrize("archive", ARCHIVES)
def test_ssv_files_are_valid_and_hold_each_set_with_qualified_names(exported, archive):
    with zipfile.ZipFile(exported / archive) as z:
        for set_name, values in ARCHIVES[archive].items():
            ps = ssp10.validate(z.read(f"resources/{set_name}.ssv"), "ssv")
            assert ps.get("name") == set_name
            assert ssp10.parameter_set(ps) == {f"{inst}.{var}": value
                                               for inst, vals in values.items()
                                               for var, value in vals.items()}


@pytest.mark.parametrize("archive", ARCHIVES)
def test_the_step_size_travels_in_every_description(exported, archive):
    """libcosim reads ``osp:FixedStepAlgorithm@baseStepSize`` under
    DefaultExperiment, OMSimulator 3.0 ``oms:FixedStepMaster@stepSize``
    under the System (docs/interoperability.md)."""
    osp = "{http://opensimulationplatform.com/SSP/OSPAnnotations}"
    oms = "{https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd}"
    with zipfile.ZipFile(exported / archive) as z:
        for name in (n for n in z.namelist() if n.endswith(".ssd")):
            doc = etree.fromstring(z.read(name))
            algo = doc.find(f"ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation"
                            f"[@type='com.opensimulationplatform']/{osp}Algorithm/"
                            f"{osp}FixedStepAlgorithm",
                            {**ssp10.NS, "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"})
            master = doc.find(f"ssd:System/ssd:Annotations/ssc:Annotation"
                              f"[@type='org.openmodelica']/{oms}Annotations/"
                              f"{oms}SimulationInformation/{oms}FixedStepMaster",
                              {**ssp10.NS, "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"})
            assert float(algo.get("baseStepSize")) == 0.01, name
            assert float(master.get("stepSize")) == 0.01 and master.get("description") == "oms-ma"
            assert etree.QName(algo).namespace and algo.prefix == "osp" and master.prefix == "oms"


@pytest.mark.parametrize("directory", ["osp", "osp-vehicle"])
def test_osp_is_configurations_carry_the_step(exported, directory):
    doc = etree.parse(str(exported / directory / "OspSystemStructure.xml"))
    ns = {"o": "http://opensimulationplatform.com/MSMI/OSPSystemStructure"}
    assert float(doc.findtext("o:BaseStepSize", namespaces=ns)) == 0.01
