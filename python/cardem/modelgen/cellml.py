"""CellML 1.0 / 1.1 into cardem's model format (docs/model-format.md, "CellML import").

The components are flattened: variables joined by connections become one
name (the name of the variable that defines it, suffixed with its component
where two definitions share a name); a variable connected in another unit
than its source's gets a conversion equation. Units become the format's
unit text, MathML its expressions (cn with their units), piecewise nested
if(). Every state is a variable with a diff equation; every variable with an
initial value and no equation is a parameter (a pipeline may set it).

What connects the model to cardem:
- The membrane potential (mV): the variable annotated oxmeta
  membrane_voltage (Chaste's annotations), or --membrane COMPONENT.VARIABLE.
- The stimulus: the variable annotated membrane_stimulus_current (or
  --stimulus): its equation (a pacing protocol in time) is replaced by
  cardem's inputs, -(I_stim + I_gap) converted to its unit: divided by the
  cell capacitance Cm_pF for a current per capacitance, times the model's own
  specific capacitance (annotated membrane_capacitance, or --specific-
  capacitance) for a current per area, or as it is for a whole-cell current.
  The sign is checked: the stimulus must enter dV/dt as an ionic current does
  (dV/dt falling as it rises); a model written the other way is refused.
- Time in seconds (some models) is converted: each rate is divided by 1000.
What cannot be translated (a MathML element outside the list below, a unit
of another kind, CellML 1.1 imports or initial values naming variables) is
refused with the element and its line.
"""
import math
import re

from lxml import etree

from ..cli import UserError
from .syntax import RESERVED as FORMAT_RESERVED
from .units import parse_unit

NS = {"c10": "http://www.cellml.org/cellml/1.0#", "c11": "http://www.cellml.org/cellml/1.1#",
      "m": "http://www.w3.org/1998/Math/MathML", "cmeta": "http://www.cellml.org/metadata/1.0#",
      "rdf": "http://www.w3.org/1999/02/22-rdf-syntax-ns#"}
OXMETA = "oxford-metadata#"
BASE = {"ampere": "A", "volt": "V", "second": "s", "metre": "m", "meter": "m", "gram": "g", "kilogram": "kg",
        "mole": "mol", "kelvin": "K", "coulomb": "C", "farad": "F", "siemens": "S", "joule": "J", "litre": "L",
        "liter": "L", "hertz": "Hz", "newton": "N", "pascal": "Pa", "watt": "W", "ohm": "ohm",
        "dimensionless": "1"}
PREFIX = {"femto": "f", "pico": "p", "nano": "n", "micro": "u", "milli": "m", "centi": "c", "kilo": "k",
          "-15": "f", "-12": "p", "-9": "n", "-6": "u", "-3": "m", "-2": "c", "3": "k"}
FUNCS = {"exp": "exp", "ln": "log", "abs": "abs", "floor": "floor", "sin": "sin", "cos": "cos", "tanh": "tanh"}
RELS = {"lt": "<", "gt": ">", "leq": "<=", "geq": ">=", "eq": "==", "neq": "!="}
# the format's reserved words, and the names the import itself adds to a model
RESERVED = FORMAT_RESERVED | {"I_stim", "I_gap", "Cm_pF", "Vm", "Cm"}


class CellMLError(UserError):
    """An error in a CellML file: 'FILE:LINE: what, and what to do'."""


def _local(el):
    return etree.QName(el).localname


def _kids(el, name=None):
    return [c for c in el if isinstance(c.tag, str) and (name is None or _local(c) == name)]


class Importer:
    def __init__(self, path, membrane=None, stimulus=None, specific_capacitance=None, capacitance_pF=None,
                 unit_fixes=(), free_numbers=False):
        self.path = path
        self.free_numbers = free_numbers
        self.unit_fixes, self.fixed_notes = {}, []
        for fx in unit_fixes:
            var, _, unit = fx.partition("=")
            if not unit or "." not in var:
                raise CellMLError(f"--unit {fx}: give COMPONENT.VARIABLE=UNIT, e.g. membrane.R=mJ/mol/K")
            try:
                parse_unit(unit)
            except ValueError as e:
                raise CellMLError(f"--unit {fx}: {e}") from None
            self.unit_fixes[tuple(var.split(".", 1))] = unit
        try:
            self.tree = etree.parse(path)
        except OSError as e:
            raise CellMLError(f"{path}: cannot read: {e}") from None
        except etree.XMLSyntaxError as e:
            raise CellMLError(f"{path}:{e.lineno}: not well-formed XML: {e.msg}") from None
        self.root = self.tree.getroot()
        ns = etree.QName(self.root).namespace
        if _local(self.root) != "model" or ns not in (NS["c10"], NS["c11"]):
            raise CellMLError(f"{path}:{self.root.sourceline}: not a CellML 1.0 or 1.1 model (root <model> in "
                              f"{NS['c10']} or {NS['c11']}; CellML 2.0 is not read)")
        self.ns = ns
        self.opt_membrane, self.opt_stimulus = membrane, stimulus
        self.opt_cspec, self.capacitance_pF = specific_capacitance, capacitance_pF
        for imp in self.root.iter("{%s}import" % ns):
            raise self.err(imp, "CellML 1.1 imports are not read: flatten the model first (e.g. with OpenCOR)")

    def err(self, el, msg):
        return CellMLError(f"{self.path}:{el.sourceline}: {msg}")

    # ---- units
    def units(self):
        self.udefs = {}
        for u in self.root.iter("{%s}units" % self.ns):
            self.udefs[u.get("name")] = u
        self.utext = {}

    def unit_text(self, name, el):
        """The format's unit text of a CellML unit name."""
        if name in self.utext:
            return self.utext[name]
        if name in BASE:
            return BASE[name]
        if name not in self.udefs:
            raise self.err(el, f"unit '{name}' is neither a CellML base unit nor defined in the model")
        d = self.udefs[name]
        if d.get("base_units") == "yes":
            raise self.err(d, f"unit '{name}' is a new base unit: only SI units are read")
        factors, mult = [], 1.0
        for u in _kids(d, "unit"):
            if u.get("offset") not in (None, "0", "0.0"):
                raise self.err(u, f"unit '{name}' has an offset (celsius?): not read")
            ref = u.get("units")
            exp = float(u.get("exponent", "1"))
            exp = int(exp) if exp == int(exp) else exp
            pre = u.get("prefix")
            mult *= float(u.get("multiplier", "1")) ** exp
            if ref in BASE:
                sym = BASE[ref]
                if pre:
                    if pre not in PREFIX:
                        try:
                            mult *= (10.0 ** int(pre)) ** exp
                        except ValueError:
                            raise self.err(u, f"unit '{name}': prefix '{pre}' is not read") from None
                    else:
                        sym = PREFIX[pre] + sym if sym != "1" else sym
                        if sym == "kkg" or sym.endswith("kg") and len(sym) > 2:
                            raise self.err(u, f"unit '{name}': a prefix on kilogram")
                text = sym
            else:
                text = self.unit_text(ref, u)
                if pre:
                    mult *= (10.0 ** _prefix_exp(pre, u, self)) ** exp
            if text == "1":
                continue
            for part in text.split():
                if re.fullmatch(r"[0-9.eE+-]+", part):
                    mult *= float(part) ** exp
                    continue
                sym, _, e = part.partition("^")
                e = float(e) if e else 1
                factors.append((sym, e * exp))
        out = " ".join((f"{s}^{e:g}" if e != 1 else s) for s, e in factors if e != 0) or "1"
        if abs(mult - 1.0) > 1e-15:
            out = f"{mult!r} {out}" if out != "1" else f"{mult!r}"
        self.utext[name] = out
        return out

    # ---- variables and connections
    def variables(self):
        self.comp = {}            # component -> {var: element}
        for c in self.root.iter("{%s}component" % self.ns):
            self.comp[c.get("name")] = {v.get("name"): v for v in _kids(c, "variable")}
        parent = {}

        def find(k):
            while parent.get(k, k) != k:
                k = parent[k]
            return k

        for conn in self.root.iter("{%s}connection" % self.ns):
            mc = _kids(conn, "map_components")
            if not mc:
                raise self.err(conn, "a connection without map_components")
            c1, c2 = mc[0].get("component_1"), mc[0].get("component_2")
            for mv in _kids(conn, "map_variables"):
                a, b = (c1, mv.get("variable_1")), (c2, mv.get("variable_2"))
                for comp, var in (a, b):
                    if comp not in self.comp or var not in self.comp[comp]:
                        raise self.err(mv, f"connection to {comp}.{var}, which the model does not declare")
                ra, rb = find(a), find(b)
                if ra != rb:
                    parent[ra] = rb
        self.group = {}
        for comp, vs in self.comp.items():
            for v in vs:
                self.group.setdefault(find((comp, v)), []).append((comp, v))
        self.root_of = {m: r for r, ms in self.group.items() for m in ms}
        for k, ((comp, var), unit) in enumerate(self.unit_fixes.items()):
            if comp not in self.comp or var not in self.comp[comp]:
                raise CellMLError(f"{self.path}: --unit {comp}.{var}={unit}: no such variable")
            el = self.comp[comp][var]
            self.fixed_notes.append(f"{comp}.{var} (line {el.sourceline}): unit {el.get('units')} taken as {unit} "
                                    f"wherever it is connected (--unit)")
            self.utext[f"__unit_fix_{k}"] = unit
            for c2, v2 in self.group[self.root_of[(comp, var)]]:
                self.comp[c2][v2].set("units", f"__unit_fix_{k}")

    def equations(self):
        """(comp, lhs var, 'eq'|'diff', rhs element, bvar) of every equation."""
        self.eqs = []
        for c in self.root.iter("{%s}component" % self.ns):
            comp = c.get("name")
            for math_el in c.iter("{%s}math" % NS["m"]):
                for ap in _kids(math_el):
                    if _local(ap) != "apply" or not _kids(ap) or _local(_kids(ap)[0]) != "eq":
                        raise self.err(ap, "only equations <apply><eq/> LHS RHS</apply> are read at the top of <math>")
                    _, lhs, rhs = _kids(ap)
                    if _local(lhs) == "ci":
                        self.eqs.append((comp, lhs.text.strip(), "eq", rhs, None, ap))
                    elif _local(lhs) == "apply" and _local(_kids(lhs)[0]) == "diff":
                        bv = _kids(lhs, "bvar")[0]
                        t = _kids(bv, "ci")[0].text.strip()
                        x = _kids(lhs, "ci")[0].text.strip()
                        self.eqs.append((comp, x, "diff", rhs, t, ap))
                    else:
                        raise self.err(lhs, "the left side of an equation must be a variable or its derivative")

    def names(self):
        """A format name for each connected set, from its defining variable."""
        defined = {}
        for comp, x, kind, rhs, t, ap in self.eqs:
            r = self.root_of[(comp, x)]
            if r in defined and defined[r][2] == kind:
                raise self.err(ap, f"{comp}.{x} is defined twice")
            if r in defined and kind == "eq" and defined[r][2] == "diff":
                raise self.err(ap, f"{comp}.{x} has both a rate and an equation")
            defined[r] = (comp, x, kind)
        self.source = {}
        for r, members in self.group.items():
            if r in defined:
                self.source[r] = (defined[r][0], defined[r][1])
                continue
            init = [m for m in members if self.comp[m[0]][m[1]].get("initial_value") is not None]
            if init:
                self.source[r] = init[0]
        used, self.name = set(), {}
        for r, (comp, var) in sorted(self.source.items(), key=lambda kv: (kv[1][1], kv[1][0])):
            n = var if re.fullmatch(r"[A-Za-z_][A-Za-z_0-9]*", var) else re.sub(r"\W", "_", var)
            if n in RESERVED:
                n = n + "_"
            if n in used:
                n = f"{n}_{comp}"
            used.add(n)
            self.name[r] = n

    def ref(self, comp, var, el):
        r = self.root_of.get((comp, var))
        if r is None:
            raise self.err(el, f"'{var}' is not a variable of component {comp}")
        if r not in self.name:
            raise self.err(el, f"{comp}.{var} has no value: no equation, no initial value, no connection to one")
        return self.name[r], r

    # ---- MathML
    def expr(self, el, comp):
        k = _local(el)
        if k == "ci":
            r0 = self.root_of.get((comp, el.text.strip()))
            if r0 is not None and r0 == getattr(self, "t_root", None):
                return "t" if self.t_scale is None else "(t / 1000 [ms/s])"
            n, r = self.ref(comp, el.text.strip(), el)
            src = self.source[r]
            if src != (comp, el.text.strip()):
                mine = self.comp[comp][el.text.strip()].get("units")
                theirs = self.comp[src[0]][src[1]].get("units")
                if mine != theirs and self.unit_text(mine, el) != self.unit_text(theirs, el):
                    self.conversions.add((n, theirs, mine))
                    return f"{n}__in_{self.safe(mine)}"
            return n
        if k == "cn":
            return self.number(el)
        if k == "pi":
            return repr(math.pi)
        if k == "exponentiale":
            return "exp(1)"
        if k == "piecewise":
            pieces = _kids(el, "piece")
            other = _kids(el, "otherwise")
            tail = self.expr(_kids(other[0])[0], comp) if other else None
            if tail is None:
                raise self.err(el, "a piecewise without <otherwise>: the format needs a value everywhere")
            for p in reversed(pieces):
                val, cond = _kids(p)
                tail = f"if({self.expr(cond, comp)}, {self.expr(val, comp)}, {tail})"
            return tail
        if k != "apply":
            raise self.err(el, f"MathML <{k}> is not translated")
        op, *args = _kids(el)
        o = _local(op)
        a = [self.expr(x, comp) for x in args if _local(x) not in ("degree", "logbase", "bvar")]
        if o == "plus":
            return "(" + " + ".join(a) + ")" if len(a) > 1 else a[0]
        if o == "minus":
            return f"(-{a[0]})" if len(a) == 1 else f"({a[0]} - {a[1]})"
        if o == "times":
            return "(" + " * ".join(a) + ")"
        if o == "divide":
            return f"({a[0]} / {a[1]})"
        if o == "power":
            return f"({a[0]} ^ {a[1]})"
        if o == "root":
            deg = [x for x in args if _local(x) == "degree"]
            if deg:
                return f"({a[0]} ^ (1 / {self.expr(_kids(deg[0])[0], comp)}))"
            return f"sqrt({a[0]})"
        if o in FUNCS:
            return f"{FUNCS[o]}({a[0]})"
        if o == "log":
            base = [x for x in args if _local(x) == "logbase"]
            if base:
                return f"(log({a[0]}) / log({self.expr(_kids(base[0])[0], comp)}))"
            return f"log10({a[0]})"
        if o in RELS:
            return f"({a[0]} {RELS[o]} {a[1]})"
        if o in ("and", "or"):
            return "(" + f" {o} ".join(a) + ")"
        if o == "not":
            return f"(not {a[0]})"
        raise self.err(op, f"MathML operator <{o}> is not translated")

    def number(self, el):
        t = (el.text or "").strip()
        if el.get("type") == "e-notation":
            sep = _kids(el, "sep")
            t = f"{t}e{sep[0].tail.strip()}"
        try:
            v = float(t)
        except ValueError:
            raise self.err(el, f"<cn>{t}</cn> is not a number") from None
        u = el.get("{%s}units" % self.ns) or el.get("{%s}units" % NS["c10"])
        s = repr(v)
        if u and u != "dimensionless" and not self.free_numbers:
            s += f" [{self.unit_text(u, el)}]"
        return f"({s})" if v < 0 else s

    def safe(self, unit):
        return re.sub(r"\W", "_", unit)

    # ---- annotations
    def oxmeta(self):
        out = {}
        for v in self.root.iter("{%s}variable" % self.ns):
            cid = v.get("{%s}id" % NS["cmeta"])
            for res in v.iter("{http://biomodels.net/biology-qualifiers/}is"):
                tag = res.get("{%s}resource" % NS["rdf"]) or ""
                if OXMETA in tag:
                    comp = v.getparent().get("name")
                    out.setdefault(tag.split(OXMETA)[1], (comp, v.get("name")))
            if cid and cid not in out and v.getparent() is not None:
                out.setdefault(cid, (v.getparent().get("name"), v.get("name")))
        return out

    def pick(self, opt, key, what, flag):
        if opt:
            comp, _, var = opt.partition(".")
            if comp not in self.comp or var not in self.comp[comp]:
                raise CellMLError(f"{self.path}: {flag} {opt}: no variable {var} in a component {comp}")
            return comp, var
        meta = self.ox.get(key)
        if not meta:
            raise CellMLError(f"{self.path}: no variable is annotated {key} (oxmeta); name the {what} with "
                              f"{flag} COMPONENT.VARIABLE")
        return meta


def _prefix_exp(pre, el, imp):
    table = {"femto": -15, "pico": -12, "nano": -9, "micro": -6, "milli": -3, "centi": -2, "deci": -1,
             "kilo": 3, "mega": 6}
    if pre in table:
        return table[pre]
    try:
        return int(pre)
    except ValueError:
        raise imp.err(el, f"prefix '{pre}' is not read") from None


def to_cdm(path, membrane=None, stimulus=None, specific_capacitance=None, capacitance_pF=None, name=None,
           unit_fixes=(), free_numbers=False):
    """The model format's text of the CellML model at path (str), and notes (list of str). unit_fixes:
    'COMPONENT.VARIABLE=UNIT' corrections of units the file gets wrong (each reported); free_numbers: the
    units of the <cn> numbers ignored (for files whose numbers' units are wrong)."""
    im = Importer(path, membrane, stimulus, specific_capacitance, capacitance_pF, unit_fixes, free_numbers)
    im.units()
    im.variables()
    im.equations()
    im.names()
    im.ox = im.oxmeta()
    im.conversions = set()
    notes = list(im.fixed_notes) + (["--free-numbers: the units of the file's numbers are ignored (each number "
                                     "is free); the variables' units are checked where they meet"]
                                    if free_numbers else [])
    vm = im.pick(membrane, "membrane_voltage", "membrane potential", "--membrane")
    st = im.pick(stimulus, "membrane_stimulus_current", "stimulus current", "--stimulus")
    vm_name, vm_root = im.ref(vm[0], vm[1], im.root)
    st_root = im.root_of[st]
    st_name = im.name.get(st_root)
    time_roots = {im.root_of[(c, t)] for c, x, k, rhs, t, ap in im.eqs if k == "diff"}
    if len(time_roots) != 1:
        raise CellMLError(f"{path}: the rates are with respect to {len(time_roots)} variables; one time is read")
    t_root = time_roots.pop()
    t_comp, t_var = im.group[t_root][0]
    t_unit = im.unit_text(im.comp[t_comp][t_var].get("units"), im.root)
    scale = {"ms": None, "s": 1000.0}.get(t_unit)
    if t_unit not in ("ms", "s"):
        raise CellMLError(f"{path}: time {t_comp}.{t_var} is in {t_unit}; ms or s are read")
    im.t_root, im.t_scale = t_root, scale
    model_name = name or re.sub(r"\W", "_", im.root.get("name", "cellml_model"))
    lines = [f"# Imported from {path} by cardem-modelgen import-cellml (CellML {im.ns.rsplit('/', 1)[-1][:-1]}).",
             f"model {model_name}", f'summary "{model_name}, imported from CellML"',
             f'reference "{_reference(im) or "the CellML file " + path.rsplit("/", 1)[-1]}"', ""]
    states = {im.root_of[(c, x)] for c, x, k, *_ in im.eqs if k == "diff"}
    defined = {im.root_of[(c, x)] for c, x, *_ in im.eqs}
    # parameters: an initial value and no equation
    for r, (comp, var) in im.source.items():
        el = im.comp[comp][var]
        if r in defined or r == t_root:
            continue
        u = im.unit_text(el.get("units"), el)
        iv = el.get("initial_value")
        try:
            float(iv)
        except ValueError:
            raise im.err(el, f"initial value '{iv}' of {comp}.{var} names a variable: not read") from None
        lines.append(f'param {im.name[r]} = {float(iv)!r} [{u}] "{comp}.{var} (line {el.sourceline})"')
    cap = im.ox.get("membrane_capacitance")
    cap_unit = parse_unit(im.unit_text(im.comp[cap[0]][cap[1]].get("units"), im.root)) if cap else None
    if cap and cap_unit.compatible(parse_unit("F")) and capacitance_pF is None:
        cname_, _ = im.ref(cap[0], cap[1], im.root)
        factor = float(f"{cap_unit.scale / 1e-12:.15g}")
        lines.append(f"Cm_pF = ({cname_} * {factor!r}) [pF]   # the model's own cell capacitance ({cap[0]}.{cap[1]})")
        notes.append(f"the cell capacitance Cm_pF is the model's {cap[0]}.{cap[1]}")
    else:
        lines.append(f'param Cm_pF = {capacitance_pF or 100.0!r} [pF] in [0.1, 100000] "cell capacitance: '
                     f'converts cardem\'s I_stim and I_gap (pA)"')
        notes.append(f"the cell capacitance Cm_pF is a parameter, {capacitance_pF or 100.0:g} pF" +
                     ("" if capacitance_pF else " (--capacitance-pF to change the default)"))
    lines.append("")
    for r in sorted(states, key=lambda r: im.name[r]):
        comp, var = im.source[r]
        el = im.comp[comp][var]
        iv = el.get("initial_value")
        if iv is None:
            raise im.err(el, f"state {comp}.{var} has no initial value")
        lines.append(f'state {im.name[r]} = {float(iv)!r} [{im.unit_text(el.get("units"), el)}] '
                     f'"{comp}.{var} (line {el.sourceline})"')
    if vm_root not in states:
        raise CellMLError(f"{path}: the membrane potential {vm[0]}.{vm[1]} is not a state")
    lines += [f"membrane {vm_name}", "", 'input I_stim [pA] "stimulus current, positive depolarises"',
              'input I_gap [pA] optional "gap-junction current, positive depolarises"',
              'output Cm [pF] = Cm_pF "cell capacitance (coupling needs it)"', ""]
    # the stimulus: cardem's currents in the unit of the model's stimulus variable
    st_el = im.comp[st[0]][st[1]]
    st_unit = im.unit_text(st_el.get("units"), st_el)
    su = parse_unit(st_unit)
    A, F, M2 = parse_unit("A"), parse_unit("A/F"), parse_unit("A/m^2")
    if su.compatible(A):
        stim = f"-(I_stim + I_gap) * {parse_unit('pA').scale / su.scale!r}"
        lines.append(f"{st_name} = ({stim}) [{st_unit}]   # cardem's currents (pA) as the model's stimulus")
    elif su.compatible(F):
        stim = f"-(I_stim + I_gap) / Cm_pF * {parse_unit('pA/pF').scale / su.scale!r}"
        lines.append(f"{st_name} = ({stim}) [{st_unit}]   # per capacitance")
    elif su.compatible(M2):
        csp = im.pick(specific_capacitance, "membrane_capacitance", "specific membrane capacitance",
                      "--specific-capacitance")
        cname_, _ = im.ref(csp[0], csp[1], st_el)
        cu = parse_unit(im.unit_text(im.comp[csp[0]][csp[1]].get("units"), st_el))
        f = parse_unit("pA/pF").scale * cu.scale / su.scale
        lines.append(f"{st_name} = (-(I_stim + I_gap) / Cm_pF * {cname_} * {f!r}) [{st_unit}]   # per area")
    else:
        raise im.err(st_el, f"stimulus {st[0]}.{st[1]} is in {st_unit}: a current, a current per capacitance "
                     f"or per area is read")
    notes.append(f"stimulus {st[0]}.{st[1]} [{st_unit}] replaced by cardem's I_stim and I_gap")
    # equations
    for comp, x, kind, rhs, t, ap in im.eqs:
        r = im.root_of[(comp, x)]
        if r == st_root and kind == "eq":
            continue
        body = im.expr(rhs, comp)
        unit = im.unit_text(im.comp[comp][x].get("units"), ap)
        if kind == "diff":
            if scale:
                body = f"({body}) / 1000 [ms/s]"
            lines.append(f"dot({im.name[r]}) = {body}   # {comp} (line {ap.sourceline})")
        else:
            lines.append(f"{im.name[r]} = {body} [{unit}]   # {comp} (line {ap.sourceline})")
    for n, theirs, mine in sorted(im.conversions):
        f = parse_unit(im.unit_text(theirs, im.root)).scale / parse_unit(im.unit_text(mine, im.root)).scale
        lines.append(f"{n}__in_{im.safe(mine)} = ({n} * {f!r}) [{im.unit_text(mine, im.root)}]   # {theirs} to {mine}")
    if scale:
        notes.append(f"time {t_comp}.{t_var} is in s: every rate divided by 1000 to be per ms")
    text, dropped = _prune("\n".join(lines) + "\n", path)
    if dropped:
        more = ", ..." if len(dropped) > 12 else ""
        notes.append(f"left out what no state, output or the membrane needs ({len(dropped)}: "
                     f"{', '.join(dropped[:12])}{more}; the pacing protocol among them)")
    return text, notes


def _prune(text, path):
    """text without the equations and parameters that nothing the module steps reads."""
    from .syntax import parse
    stmts = parse(text, path)
    eqs = {st.name: st for st in stmts if st.kind == "eq"}
    need, stack = set(), []
    for st in stmts:
        if st.kind in ("dot", "output"):
            stack.extend(st.expr.names())
    while stack:
        n = stack.pop()
        if n in need:
            continue
        need.add(n)
        if n in eqs:
            stack.extend(eqs[n].expr.names())
    drop = {st.line: st.name for st in stmts
            if st.kind in ("eq", "param") and st.name not in need}
    lines = text.split("\n")
    kept = [ln for k, ln in enumerate(lines, 1) if k not in drop]
    return "\n".join(kept), sorted(drop.values())


def _reference(im):
    for el in im.root.iter():
        if isinstance(el.tag, str) and _local(el) in ("title",) and el.text and len(el.text.strip()) > 10:
            return " ".join(el.text.split())[:200].replace('"', "'")
    return None


def stimulus_sign(m):
    """dV/dt at the initial state with I_stim 0 and 1 pA (the model checked): a depolarising stimulus must
    raise it. Returns the difference (mV/ms per pA)."""
    from .analysis import initial_values
    from .model import evaluate
    env = {"t": 0.0}
    env.update({n: p.value for n, p in m.params.items()})
    env.update({n: c.value for n, c in m.consts.items()})
    env.update(initial_values(m))
    out = []
    for i_stim in (0.0, 1.0):
        e = dict(env, I_stim=i_stim, I_gap=0.0)
        for n in m.order:
            e[n] = evaluate(m.eqs[n].expr, e)
        out.append(evaluate(m.dots[m.membrane.name].expr, e))
    return out[1] - out[0]
