"""Complete the modelDescription.xml that pythonfmu 0.7 writes, literally to FMI 2.0 (§2.2).

pythonfmu leaves out units and writes a ModelStructure without InitialUnknowns, which
``fmpy.validation.validate_fmu`` rejects. Here we add
- ``UnitDefinitions`` (FMI 2.0 §2.2.2), one ``Unit`` per unit string used, with its ``BaseUnit``
  exponents and factor from :mod:`cosim.units`;
- the ``unit`` attribute of each ``Real`` variable that has one;
- ``ModelStructure`` (§2.2.8): ``Outputs`` lists every output; ``InitialUnknowns`` every output
  with ``initial`` "approx" or "calculated" and every calculated parameter, in index order.
  ``dependencies`` is left out, which the standard reads as "depends on all knowns".
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from xml.dom.minidom import parseString

from cosim.units import parse_unit

# FMI 2.0 fmiModelDescription children, in the order the schema requires
_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
          "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure")
# cosim.units dimension order is (m, kg, s, A, K, rad); FMI BaseUnit attribute names
_BASE = ("m", "kg", "s", "A", "K", "rad")


def unit_element(unit: str) -> ET.Element:
    u = parse_unit(unit)
    el = ET.Element("Unit", name=unit)
    attrs = {name: str(p) for name, p in zip(_BASE, u.dims) if p}
    if u.scale != 1.0:
        attrs["factor"] = repr(float(u.scale))
    ET.SubElement(el, "BaseUnit", attrs)
    return el


def complete_model_description(xml: bytes, units: dict[str, str],
                               starts: dict[str, float] | None = None,
                               groups: list[tuple[str, str, bool]] | None = None) -> bytes:
    """Return the model description with units and a valid ModelStructure.

    ``units`` maps an FMI variable name to its unit string; names not in it keep no unit.
    ``starts`` maps names to exact start values: pythonfmu writes 16 significant digits, which
    does not round-trip every double, so starts are rewritten with ``repr`` (17 when needed).
    ``groups`` [(variable, group, summary)] go into ``VendorAnnotations/Tool[@name="rotorcosim"]``
    (FMI 2.0 §2.2.6): the log channel and summary flag of each (array) variable, which
    :class:`cosim.fmu.FmuComponent` reads back.
    """
    starts = starts or {}
    root = ET.fromstring(xml)
    variables = root.find("ModelVariables")
    used: list[str] = []
    outputs, initial_unknowns = [], []
    for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        real = sv.find("Real")
        unit = units.get(sv.get("name"))
        if real is not None and real.get("start") is not None and sv.get("name") in starts:
            real.set("start", repr(float(starts[sv.get("name")])))
        if real is not None and unit:
            real.set("unit", unit)
            if unit not in used:
                used.append(unit)
        causality = sv.get("causality", "local")
        initial = sv.get("initial", "calculated")
        if causality == "output":
            outputs.append(index)
            if initial in ("approx", "calculated"):
                initial_unknowns.append(index)
        elif causality == "calculatedParameter":
            initial_unknowns.append(index)

    for old in root.findall("UnitDefinitions") + root.findall("ModelStructure"):
        root.remove(old)
    if groups:
        tool = ET.SubElement(ET.SubElement(root, "VendorAnnotations"), "Tool", name="rotorcosim")
        node = ET.SubElement(tool, "Variables")
        for name, group, summary in groups:
            ET.SubElement(node, "Variable", name=name, group=group,
                          summary="true" if summary else "false")
    if used:
        unit_defs = ET.Element("UnitDefinitions")
        for unit in sorted(used):
            unit_defs.append(unit_element(unit))
        root.append(unit_defs)
    structure = ET.Element("ModelStructure")
    if outputs:
        node = ET.SubElement(structure, "Outputs")
        for i in outputs:
            ET.SubElement(node, "Unknown", index=str(i))
    if initial_unknowns:
        node = ET.SubElement(structure, "InitialUnknowns")
        for i in initial_unknowns:
            ET.SubElement(node, "Unknown", index=str(i))
    root.append(structure)

    children = list(root)
    for child in children:
        root.remove(child)
    for child in sorted(children, key=lambda c: _ORDER.index(c.tag) if c.tag in _ORDER else len(_ORDER)):
        root.append(child)
    for el in root.iter():   # drop the old indentation before pretty-printing again
        if el.text is not None and not el.text.strip():
            el.text = None
        el.tail = None
    return parseString(ET.tostring(root, encoding="UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")
