"""Completing a pythonfmu model description so that it passes ``fmpy validate`` (standard library only).

pythonfmu 0.7.0 writes no units, no min/max and no ``ModelStructure/InitialUnknowns``. Each FMU class
describes its variables once as :class:`VariableSpec` rows; :func:`complete_model_description` adds
``<UnitDefinitions>`` (from :mod:`turntrac.units`) right after ``<CoSimulation>``, ``unit``/``min``/``max``
on every ``<Real>``, and the output and initial-unknown dependencies. It runs when an FMU is built.
"""

import math
from dataclasses import dataclass
from xml.etree.ElementTree import Element, SubElement

from .units import UNITS


@dataclass(frozen=True)
class VariableSpec:
    """One FMU variable: what the model description says of it."""

    name: str
    causality: str        # "input", "output", "parameter"
    kind: str             # "Real", "Boolean", "Integer"
    start: object         # start value (inputs and parameters), None for outputs
    unit: str             # a key of turntrac.units.UNITS ("1" for dimensionless); "" for non-Real
    description: str
    min: float = -math.inf
    max: float = math.inf


def _fmt(x):
    return f"{x:.16g}"


def complete_model_description(root, specs, initial_dependencies=("input", "parameter")):
    """Add units, bounds and the model structure to a pythonfmu ``fmiModelDescription`` element.

    Parameters
    ----------
    root : xml.etree.ElementTree.Element
        What ``Fmi2Slave.to_xml`` returned.
    specs : iterable of VariableSpec
        Every registered variable, by name.
    initial_dependencies : tuple of str
        Causalities that the outputs depend on at initialisation.
    """
    by_name = {s.name: s for s in specs}
    variables = root.find("ModelVariables")
    index = {}  # name -> 1-based index
    used_units = []
    for i, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        name = sv.get("name")
        spec = by_name[name]
        index[name] = i
        sv.set("description", spec.description)
        integer = sv.find("Integer")
        if integer is not None:
            for attr in ("min", "max"):
                if math.isfinite(getattr(spec, attr)):
                    integer.set(attr, str(int(getattr(spec, attr))))
        real = sv.find("Real")
        if real is not None:
            if spec.unit not in UNITS:
                raise ValueError(f"variable {name}: unit {spec.unit!r} is not in turntrac.units.UNITS")
            real.set("unit", spec.unit)
            if spec.unit not in used_units:
                used_units.append(spec.unit)
            if math.isfinite(spec.min):
                real.set("min", _fmt(spec.min))
            if math.isfinite(spec.max):
                real.set("max", _fmt(spec.max))

    # <UnitDefinitions> right after <CoSimulation>
    unit_defs = Element("UnitDefinitions")
    for name in used_units:
        unit = SubElement(unit_defs, "Unit", {"name": name})
        SubElement(unit, "BaseUnit", {k: str(v) for k, v in UNITS[name].items()})
    children = list(root)
    pos = next(i for i, c in enumerate(children) if c.tag == "CoSimulation") + 1
    root.insert(pos, unit_defs)

    # <ModelStructure>: outputs depend on the inputs; at initialisation also on the parameters
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs = [s.name for s in specs if s.causality == "output"]
    inputs = " ".join(str(index[s.name]) for s in specs if s.causality == "input")
    initial = " ".join(str(index[s.name]) for s in specs if s.causality in initial_dependencies)
    if outputs:
        out_node = SubElement(structure, "Outputs")
        for name in sorted(outputs, key=index.get):
            SubElement(out_node, "Unknown", {"index": str(index[name]), "dependencies": inputs,
                                             "dependenciesKind": " ".join(["dependent"] * len(inputs.split()))})
        init_node = SubElement(structure, "InitialUnknowns")
        for name in sorted(outputs, key=index.get):
            SubElement(init_node, "Unknown", {"index": str(index[name]), "dependencies": initial})
    return root


def register_variables(slave, specs, pythonfmu):
    """Register ``specs`` on a pythonfmu ``Fmi2Slave`` and set their start values as attributes.

    ``pythonfmu`` is the pythonfmu module (passed in, so that this package itself never imports it).
    Inputs and Real outputs are continuous, Boolean/Integer outputs discrete, parameters fixed.
    """
    causality = {"input": pythonfmu.Fmi2Causality.input, "output": pythonfmu.Fmi2Causality.output,
                 "parameter": pythonfmu.Fmi2Causality.parameter}
    V = pythonfmu.Fmi2Variability
    kinds = {"Boolean": pythonfmu.Boolean, "Integer": pythonfmu.Integer, "Real": pythonfmu.Real}
    slave._real_names = {}  # value reference -> attribute of each Real input and output (FastRealAccess)
    for spec in specs:
        start = spec.start if spec.start is not None else {"Boolean": False, "Integer": 0}.get(spec.kind, 0.0)
        setattr(slave, spec.name, start)
        if spec.causality == "parameter":
            variability = V.fixed
        elif spec.kind == "Real":
            variability = V.continuous
        else:
            variability = V.discrete
        var = kinds[spec.kind](spec.name, causality=causality[spec.causality], description=spec.description,
                               variability=variability)
        slave.register_variable(var)
        if spec.kind == "Real" and spec.causality != "parameter":
            slave._real_names[var.value_reference] = spec.name


class FastRealAccess:
    """``get_real``/``set_real`` for a pythonfmu slave whose Real inputs and outputs are plain instance
    attributes registered by :func:`register_variables`: two dictionary lookups per value, where
    pythonfmu 0.7.0 calls a getter (or setter) closure and checks the type of each value (for 41
    outputs: ~2 µs instead of ~5 µs per getReal). Put it before ``Fmi2Slave`` among the bases. A call
    that names a parameter (which a slave may keep behind a property) or a variable that is not a Real
    goes to pythonfmu's method as a whole, which uses the variables' getters and setters, or raises
    its TypeError."""

    def get_real(self, vrs):
        d, names = self.__dict__, self._real_names
        try:
            return [d[names[vr]] for vr in vrs]
        except KeyError:
            return super().get_real(vrs)

    def set_real(self, vrs, values):
        d, names = self.__dict__, self._real_names
        try:
            for vr, value in zip(vrs, values):
                d[names[vr]] = value
        except KeyError:
            super().set_real(vrs, values)
