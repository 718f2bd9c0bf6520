"""A model of the format, checked (docs/model-format.md): every name defined
once and used only where defined, one rate per state, the algebraic
equations in an order without cycles, and the units of every equation.

Units: a number written with a unit ("20 [mV]") has it; a number without
one is free: in a sum, difference, comparison, min, max or the branches of
an if it takes the unit of the other side, and a product, quotient or
power with a free number is free. A variable whose equation comes out free
must say its unit ("tau = 20.3 + 138 * exp(...) [ms]"), and that unit is
then checked wherever the variable is used. Everything else is checked: a
sum of mV and ms, exp() of mV, a rate whose unit is not the state's per
ms, an output or an annotated equation of the wrong unit are errors that
name the file, line and both units.
"""
import math

from .syntax import ModelError, Node, RESERVED, parse
from .units import ONE, Unit, UnitError, parse_unit

MS = parse_unit("ms")
MV = parse_unit("mV")
BOOL = "bool"

# units tried, in order, to print a unit the way a physiologist writes it
FRIENDLY = ("1", "mV", "ms", "1/ms", "mV/ms", "mM", "uM", "mM/ms", "uM/ms", "pA", "pA/pF", "nA", "pF", "uF",
            "nS", "nS/pF", "mS/uF", "uA/uF", "uF/cm^2", "uA/cm^2", "mS/cm^2", "um", "um^2", "um^3", "pL", "uL",
            "nL", "L", "J/mol/K", "C/mol", "K", "mol", "mmol", "1/mV", "1/mM", "mV^-1 ms^-1", "1/mM/ms", "kPa",
            "N", "mN", "uN", "nN", "s", "mJ/mol/K", "C", "fC", "pC")
_FRIENDLY = [(t, parse_unit(t)) for t in FRIENDLY]


def show(u):
    """A unit as written in models ('pA/pF' rather than 'kg m^2 s^-3 A^-1 / F')."""
    if u is None:
        return "free (a number without a unit)"
    if u == BOOL:
        return "a condition"
    names = [t for t, f in _FRIENDLY if f.same(u)]
    if names:
        return names[0] + (f" (= {', '.join(names[1:])})" if len(names) > 1 else "")
    for t, f in _FRIENDLY:      # a multiple of a friendly unit
        if f.compatible(u):
            return f"{u.scale / f.scale:.6g} {t}"
    return str(u)


class Model:
    """The checked model: declarations by kind, equations by name, the order of the algebraic
    equations, and the unit of every name."""

    def __init__(self, path):
        self.path = path
        self.name = self.version = self.summary = self.reference = None
        self.params, self.consts, self.states, self.inputs = {}, {}, {}, {}
        self.outputs, self.eqs, self.dots = [], {}, {}
        self.membrane = None
        self.order = []        # algebraic equations, each after everything it reads
        self.units = {"t": MS}
        self.warnings = []

    def where(self, st):
        return f"{self.path}:{st.line}"

    def decl(self, name):
        """The statement defining name (param, const, state, input or equation), or None."""
        for d in (self.params, self.consts, self.states, self.inputs, self.eqs):
            if name in d:
                return d[name]
        return None

    def kind(self, name):
        for k, d in (("param", self.params), ("const", self.consts), ("state", self.states),
                     ("input", self.inputs), ("eq", self.eqs)):
            if name in d:
                return k
        return "time" if name == "t" else None


def _unit(model, text, st, line=None):
    try:
        return parse_unit(text)
    except UnitError as e:
        raise ModelError(f"{model.path}:{line or st.line}: {e}") from None


def load(path, text=None):
    """Parse and check the model file at path (text: its contents, if already read). Raises ModelError."""
    if text is None:
        try:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
        except OSError as e:
            raise ModelError(f"{path}: cannot read the model: {e.strerror}") from None
        except UnicodeDecodeError as e:
            raise ModelError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    return check(parse(text, path), path)


def check(stmts, path):
    m = Model(path)
    seen = {}
    if not stmts:
        raise ModelError(f"{path}: the model is empty; it starts with 'model NAME'")
    if stmts[0].kind != "model":
        raise ModelError(f"{path}:{stmts[0].line}: a model starts with 'model NAME'")
    for st in stmts:
        if st.kind in ("model", "version", "summary", "reference"):
            attr = "name" if st.kind == "model" else st.kind
            if getattr(m, attr) is not None:
                raise ModelError(f"{path}:{st.line}: a second '{st.kind}' (the model has one)")
            setattr(m, attr, st.name if st.kind == "model" else st.value)
            continue
        if st.kind == "membrane":
            if m.membrane is not None:
                raise ModelError(f"{path}:{st.line}: a second 'membrane' (the model has one membrane potential)")
            m.membrane = st
            continue
        if st.kind == "output":
            if any(o.name == st.name for o in m.outputs):
                raise ModelError(f"{path}:{st.line}: output {st.name} is written twice")
            m.outputs.append(st)
            continue
        if st.kind == "dot":
            if st.name in m.dots:
                raise ModelError(f"{path}:{st.line}: a second rate dot({st.name}) (first at line "
                                 f"{m.dots[st.name].line})")
            m.dots[st.name] = st
            continue
        if st.name in seen:
            raise ModelError(f"{path}:{st.line}: '{st.name}' is defined twice (first at line {seen[st.name].line})")
        seen[st.name] = st
        {"param": m.params, "const": m.consts, "state": m.states, "input": m.inputs, "eq": m.eqs}[st.kind][st.name] = st
    for what in ("summary", "reference"):
        if getattr(m, what) is None:
            raise ModelError(f"{path}: the model has no {what}; add a line: {what} \"...\"")
    m.version = m.version or "1.0.0"
    if not m.states:
        raise ModelError(f"{path}: the model has no state")
    _declarations(m)
    _rates(m)
    _order(m)
    _check_units(m)
    _unused(m)
    return m


def _declarations(m):
    for d in (m.params, m.consts, m.states, m.inputs):
        for st in d.values():
            m.units[st.name] = _unit(m, st.unit, st, st.unit_line)
            if st.range and isinstance(st.value, float) and not st.range[0] <= st.value <= st.range[1]:
                raise ModelError(f"{m.where(st)}: {st.name} = {st.value:g} lies outside its range "
                                 f"[{st.range[0]:g}, {st.range[1]:g}]")
    for st in m.eqs.values():
        if st.unit is not None:
            m.units[st.name] = _unit(m, st.unit, st, st.unit_line)
    if m.membrane is not None:
        v = m.membrane.name
        if v not in m.states:
            raise ModelError(f"{m.where(m.membrane)}: membrane {v}: '{v}' is not a state of the model")
        if not m.units[v].same(MV):
            raise ModelError(f"{m.where(m.membrane)}: membrane {v} is in {show(m.units[v])}; the membrane "
                             f"potential is in mV")
        if any(o.name == "Vm" for o in m.outputs):
            o = next(o for o in m.outputs if o.name == "Vm")
            raise ModelError(f"{m.where(o)}: output Vm: the membrane state {v} is written to Vm already "
                             f"(membrane {v}, line {m.membrane.line}); remove this output")
    for o in m.outputs:
        m.units["output " + o.name] = _unit(m, o.unit, o, o.unit_line)
        if o.name in m.inputs:
            raise ModelError(f"{m.where(o)}: {o.name} is both an input and an output of the model")


def _rates(m):
    for name, st in m.dots.items():
        if name not in m.states:
            k = m.kind(name)
            raise ModelError(f"{m.where(st)}: dot({name}): '{name}' is "
                             + (f"a {k}, not a state" if k else "not declared; declare it: state "
                                f"{name} = VALUE [UNIT]"))
    for name, st in m.states.items():
        if name not in m.dots:
            raise ModelError(f"{m.where(st)}: state {name} has no rate; add dot({name}) = ...")


def _used(m, node, st):
    """Check that every name node reads is defined."""
    for n in node.names():
        if n != "t" and m.decl(n) is None:
            raise ModelError(f"{m.path}:{st.line}: '{n}' is not defined (a param, const, state, input or an "
                             f"equation NAME = ...)")


def _order(m):
    """The algebraic equations in an order where each follows what it reads; a cycle is an error."""
    for st in list(m.eqs.values()) + list(m.dots.values()) + m.outputs:
        _used(m, st.expr, st)
    state = {}      # name -> 1 visiting, 2 done
    order = []

    def visit(name, chain):
        if state.get(name) == 2:
            return
        if state.get(name) == 1:
            cyc = chain[chain.index(name):] + [name]
            raise ModelError(f"{m.where(m.eqs[name])}: the equations form a cycle: "
                             + " -> ".join(f"{c} (line {m.eqs[c].line})" for c in cyc))
        state[name] = 1
        for n in m.eqs[name].expr.names():
            if n in m.eqs:
                visit(n, chain + [name])
        state[name] = 2
        order.append(name)

    for name in m.eqs:
        visit(name, [])
    m.order = order


def unit_of(m, node, st):
    """The unit of an expression (Unit, None for free, BOOL for a condition); ModelError on a mismatch."""
    def err(n, msg):
        return ModelError(f"{m.path}:{n.line}:{n.col}: {msg}")

    def same(n, a, b, what):
        if a is None:
            return b
        if b is None:
            return a
        if a == BOOL or b == BOOL:
            raise err(n, f"{what} of a condition: conditions only go into if(), and, or, not")
        if not a.same(b):
            raise err(n, f"{what} of {show(a)} and {show(b)}: the two sides must have the same unit"
                      + ("" if not a.compatible(b) else " (they differ by a factor: convert one)"))
        return a

    def num(n, a, what):
        if a == BOOL:
            raise err(n, f"{what} of a condition")
        return a

    def const_value(n):
        if n.kind == "num" and n.unit is None:
            return n.value
        if n.kind == "neg" and n.args[0].kind == "num" and n.args[0].unit is None:
            return -n.args[0].value
        return None

    def go(n):
        k = n.kind
        if k == "num":
            return _unit(m, n.unit, st, n.line) if n.unit else None
        if k == "name":
            if n.value not in m.units:
                raise err(n, f"the unit of '{n.value}' is not known here")
            return m.units[n.value]
        if k == "neg":
            return num(n, go(n.args[0]), "minus")
        if k == "bin":
            a, b = go(n.args[0]), go(n.args[1])
            if n.value in "+-":
                return same(n, a, b, "'+'" if n.value == "+" else "'-'")
            a, b = num(n, a, f"'{n.value}'"), num(n, b, f"'{n.value}'")
            if n.value == "*":
                return None if a is None or b is None else a * b
            if n.value == "/":
                return None if a is None or b is None else a / b
            return power(n, a, b, n.args[1])
        if k == "call":
            f = n.value
            if f == "if":
                c = go(n.args[0])
                if c != BOOL:
                    raise err(n, "if(CONDITION, A, B): the first argument must be a comparison, e.g. V < -40")
                return same(n, go(n.args[1]), go(n.args[2]), "if()'s branches")
            args = [num(n, go(a), f + "()") for a in n.args]
            if f in ("exp", "expm1", "log", "log10", "log1p", "sin", "cos", "tanh"):
                a = args[0]
                if a is not None and not a.dimensionless:
                    raise err(n, f"{f}() of {show(a)}: its argument must be dimensionless (divide by a "
                              f"quantity of the same unit)")
                return ONE
            if f == "sqrt":
                return None if args[0] is None else args[0] ** 0.5
            if f in ("abs", "floor"):
                return args[0]
            if f in ("min", "max"):
                return same(n, args[0], args[1], f + "()")
            if f == "pow":
                return power(n, args[0], args[1], n.args[1])
        if k == "cmp":
            same(n, num(n, go(n.args[0]), "comparison"), num(n, go(n.args[1]), "comparison"),
                 f"comparison '{n.value}'")
            return BOOL
        if k in ("and", "or", "not"):
            for a in n.args:
                if go(a) != BOOL:
                    raise err(n, f"'{k}' joins conditions (comparisons), not quantities")
            return BOOL
        raise err(n, f"cannot work out the unit of {k}")

    def power(n, a, b, bnode):
        if b is not None and b != BOOL and not b.dimensionless:
            raise err(n, f"an exponent must be dimensionless, not {show(b)}")
        if a is None or a.dimensionless:
            return a if a is None else ONE
        e = const_value(bnode)
        if e is None:
            raise err(n, f"a power of {show(a)} needs a constant exponent (a number), so that its unit is known")
        return a ** e

    return go(node)


def _check_units(m):
    for name in m.order:
        st = m.eqs[name]
        u = unit_of(m, st.expr, st)
        if u == BOOL:
            raise ModelError(f"{m.where(st)}: {name} is a condition; use it inside if()")
        if st.unit is None:
            if u is None:
                raise ModelError(f"{m.where(st)}: the unit of {name} cannot be worked out (its numbers have no "
                                 f"units); give it at the end of the line: {name} = ... [UNIT]")
            m.units[name] = u
        elif u is not None and not u.same(m.units[name]):
            raise ModelError(f"{m.where(st)}: {name} is declared [{st.unit}] but its equation gives {show(u)}")
    for name, st in m.dots.items():
        u = unit_of(m, st.expr, st)
        want = m.units[name] / MS
        if u == BOOL or (u is not None and not u.same(want)):
            raise ModelError(f"{m.where(st)}: dot({name}) is in {show(u)}; the rate of {name} "
                             f"[{m.states[name].unit}] must be in {show(want)}")
    for o in m.outputs:
        u = unit_of(m, o.expr, o)
        want = m.units["output " + o.name]
        if u == BOOL or (u is not None and not u.same(want)):
            raise ModelError(f"{m.where(o)}: output {o.name} is declared [{o.unit}] but its expression gives "
                             f"{show(u)}")


def _unused(m):
    read = set()
    for st in list(m.eqs.values()) + list(m.dots.values()) + m.outputs:
        read.update(st.expr.names())
    for d, what in ((m.params, "param"), (m.consts, "const"), (m.inputs, "input"), (m.eqs, "equation")):
        for name, st in d.items():
            if name not in read:
                m.warnings.append(f"{m.where(st)}: {what} {name} is never used")


# ---- evaluation (initial values, checks) ------------------------------------------

_F = {"exp": math.exp, "expm1": math.expm1, "log": math.log, "log10": math.log10, "log1p": math.log1p,
      "sqrt": math.sqrt, "abs": abs, "sin": math.sin, "cos": math.cos, "tanh": math.tanh, "floor": math.floor,
      "pow": math.pow, "min": min, "max": max}


def evaluate(node, env):
    """The value of an expression with the names in env (dict name -> float); numbers with a unit are
    taken as written (the model's arithmetic is in its declared units)."""
    k = node.kind
    if k == "num":
        return node.value
    if k == "name":
        return env[node.value]
    if k == "neg":
        return -evaluate(node.args[0], env)
    if k == "bin":
        a, b = evaluate(node.args[0], env), evaluate(node.args[1], env)
        return {"+": a + b, "-": a - b, "*": a * b}.get(node.value) if node.value in "+-*" else \
            (a / b if node.value == "/" else math.pow(a, b))
    if k == "call":
        if node.value == "if":
            return evaluate(node.args[1], env) if evaluate(node.args[0], env) else evaluate(node.args[2], env)
        return _F[node.value](*(evaluate(a, env) for a in node.args))
    if k == "cmp":
        a, b = evaluate(node.args[0], env), evaluate(node.args[1], env)
        return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b, "==": a == b, "!=": a != b}[node.value]
    if k == "and":
        return evaluate(node.args[0], env) and evaluate(node.args[1], env)
    if k == "or":
        return evaluate(node.args[0], env) or evaluate(node.args[1], env)
    if k == "not":
        return not evaluate(node.args[0], env)
    raise ValueError(k)


__all__ = ["Model", "ModelError", "Node", "RESERVED", "Unit", "check", "evaluate", "load", "show", "unit_of"]
