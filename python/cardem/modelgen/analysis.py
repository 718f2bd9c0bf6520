"""What the generator finds in a checked model (sympy, Debian's python3-sympy):
which states are linear in themselves (so Rush-Larsen integrates them exactly
for frozen coefficients) and the steady values of states declared 'steady'.

A state x with rate f is linear in itself when f = a + b x with a and b free
of x (after inlining the equations that depend on x); then the Rush-Larsen
step over dt, with the coefficients at the start of the step, is
    x + f (exp(b dt) - 1) / b     ( = x_inf + (x - x_inf) exp(-dt / tau),
                                     x_inf = -a / b, tau = -1 / b ),
and its steady value is -a / b. Every other state is stepped by forward Euler.
"""
import math

import sympy

from .model import ModelError, evaluate

_FN = {"exp": sympy.exp, "log": sympy.log, "sqrt": sympy.sqrt, "abs": sympy.Abs, "sin": sympy.sin,
       "cos": sympy.cos, "tanh": sympy.tanh, "floor": sympy.floor, "min": sympy.Min, "max": sympy.Max}


def symbols(m):
    """One real sympy symbol per name of the model (and t)."""
    names = ["t"] + list(m.params) + list(m.consts) + list(m.states) + list(m.inputs) + list(m.eqs)
    return {n: sympy.Symbol(n, real=True) for n in names}


def to_sympy(node, sym, rational=False):
    """The sympy expression of a node, names as symbols (equations not inlined); rational: numbers as the
    exact rationals of their decimals (so that zeros and limits come out exact)."""
    k = node.kind
    if k == "num":
        v = node.value
        if rational:
            return sympy.Rational(repr(v))
        return sympy.Integer(int(v)) if float(v).is_integer() and abs(v) < 1e15 else sympy.Float(repr(v), 17)
    if k == "name":
        return sym[node.value]
    a = [to_sympy(x, sym, rational) for x in node.args]
    if k == "neg":
        return -a[0]
    if k == "bin":
        return {"+": lambda: a[0] + a[1], "-": lambda: a[0] - a[1], "*": lambda: a[0] * a[1],
                "/": lambda: a[0] / a[1], "^": lambda: a[0] ** a[1]}[node.value]()
    if k == "call":
        f = node.value
        if f == "if":
            return sympy.Piecewise((a[1], a[0]), (a[2], True))
        if f == "expm1":
            return sympy.exp(a[0]) - 1
        if f == "log10":
            return sympy.log(a[0], 10)
        if f == "log1p":
            return sympy.log(1 + a[0])
        if f == "pow":
            return a[0] ** a[1]
        return _FN[f](*a)
    if k == "cmp":
        return {"<": sympy.Lt, "<=": sympy.Le, ">": sympy.Gt, ">=": sympy.Ge, "==": sympy.Eq,
                "!=": sympy.Ne}[node.value](a[0], a[1])
    if k == "and":
        return sympy.And(*a)
    if k == "or":
        return sympy.Or(*a)
    if k == "not":
        return sympy.Not(a[0])
    raise ValueError(k)


def depends(m):
    """{equation name: set of states it depends on, through other equations}."""
    dep = {}
    for name in m.order:
        s = set()
        for n in m.eqs[name].expr.names():
            if n in m.states:
                s.add(n)
            elif n in dep:
                s |= dep[n]
        dep[name] = s
    return dep


class Scheme:
    """How a state is stepped: 'rl' with its coefficients a, b (sympy, in the model's symbols with the
    equations that do not depend on the state left as symbols), or 'fe' and why."""

    def __init__(self, state, kind, a=None, b=None, why="", frozen=()):
        self.state, self.kind, self.a, self.b, self.why = state, kind, a, b, why
        self.frozen = list(frozen)   # equations depending on the state, taken at the start of the step


CONST, LINEAR, NONLINEAR = 0, 1, 2


def linearity(m, node, x, memo, through=True):
    """CONST (free of x), LINEAR (a + b x, a and b free of x) or NONLINEAR, by the expression's structure
    (memo: {equation: its linearity in x}); through=False takes the equations it reads as given (the rate
    as written: (x_inf - x) / tau is linear in x even where x_inf depends on x)."""
    k = node.kind
    if k == "num":
        return CONST
    if k == "name":
        n = node.value
        if n == x:
            return LINEAR
        if n in m.eqs and through:
            if n not in memo:
                memo[n] = linearity(m, m.eqs[n].expr, x, memo)
            return memo[n]
        return CONST
    a = [linearity(m, c, x, memo, through) for c in node.args]
    if k == "neg":
        return a[0]
    if k == "bin":
        if node.value in "+-":
            return max(a)
        if node.value == "*":
            return NONLINEAR if a[0] and a[1] else max(a)
        if node.value == "/":
            return a[0] if a[1] == CONST else NONLINEAR
        # power: x^1 is x; anything else of x is not linear
        if a[1] == CONST and a[0] == LINEAR and node.args[1].kind == "num" and node.args[1].value == 1:
            return LINEAR
        return CONST if max(a) == CONST else NONLINEAR
    if k == "call" and node.value == "if" and a[0] == CONST:
        return max(a[1], a[2])
    return CONST if max(a) == CONST else NONLINEAR


def schemes(m):
    """{state: Scheme} for every state of the model."""
    sym = symbols(m)
    dep = depends(m)
    out = {}
    for x in m.states:
        if m.states[x].euler:
            out[x] = Scheme(x, "fe", why="declared euler in the model")
            continue
        lin = linearity(m, m.dots[x].expr, x, {})
        frozen = []
        if lin == NONLINEAR and linearity(m, m.dots[x].expr, x, {}, through=False) == LINEAR:
            # linear as written: Rush-Larsen with the coefficients at the start of the step (the usual
            # convention for gates whose x_inf or tau depends on the gate itself, e.g. CRN's u and v)
            frozen = [n for n in m.dots[x].expr.names() if n in m.eqs and x in dep[n]]
            lin = LINEAR
        if lin == NONLINEAR:
            out[x] = Scheme(x, "fe", why="its rate is not linear in it")
            continue
        if lin == CONST:
            out[x] = Scheme(x, "fe", why="its rate does not depend on it")
            continue
        f = to_sympy(m.dots[x].expr, sym)
        if not frozen:
            for n in reversed(m.order):     # inline the equations whose value depends on x, outermost first
                if x in dep[n] and f.has(sym[n]):
                    f = f.subs(sym[n], to_sympy(m.eqs[n].expr, sym))
        xs = sym[x]
        b = sympy.diff(f, xs)
        a = f.subs(xs, 0)
        if b.has(xs) or a.has(xs):
            raise AssertionError(f"{x}: linearity() said linear but the coefficients depend on it")
        if b == 0:
            out[x] = Scheme(x, "fe", why="its rate does not depend on it")
            continue
        out[x] = Scheme(x, "rl", a=a, b=b, why="linear in itself" if not frozen else
                        f"linear as written; {', '.join(frozen)} depend{'s' if len(frozen) == 1 else ''} on it and "
                        f"{'is' if len(frozen) == 1 else 'are'} frozen over the step", frozen=frozen)
    return out


def initial_values(m, sch=None):
    """{state: initial value}: the number given, or for 'steady' the steady value -a / b of its rate at the
    initial values of the others (inputs 0, t 0). ModelError when a 'steady' state cannot have one."""
    sch = sch or schemes(m)
    env = {"t": 0.0}
    env.update({n: p.value for n, p in m.params.items()})
    env.update({n: c.value for n, c in m.consts.items()})
    env.update({n: 0.0 for n in m.inputs})
    steady = [x for x, st in m.states.items() if st.value == "steady"]
    for x in steady:
        if sch[x].kind != "rl" or sch[x].frozen:
            why = f"its rate is not linear in {x}" if sch[x].frozen else sch[x].why.replace(" it", " " + x)
            raise ModelError(f"{m.where(m.states[x])}: state {x} = steady: {why}, so {x} has no steady value of "
                             f"its own; give a number")
    env.update({x: st.value for x, st in m.states.items() if st.value != "steady"})
    sym = symbols(m)
    dep = depends(m)
    left = list(steady)
    while left:
        ready = [x for x in left if not ({str(s) for s in (sch[x].a.free_symbols | sch[x].b.free_symbols)}
                                         & set(left) - {x})
                 and not any(dep.get(str(s), set()) & (set(left) - {x})
                             for s in (sch[x].a.free_symbols | sch[x].b.free_symbols))]
        if not ready:
            raise ModelError(f"{m.where(m.states[left[0]])}: the steady values of {', '.join(left)} depend on "
                             f"each other; give one of them a number")
        vals = _eq_values(m, env, skip=set(left))
        for x in ready:
            ab = {str(s): vals[str(s)] for s in sch[x].a.free_symbols | sch[x].b.free_symbols}
            a = float(sch[x].a.subs({sym[k]: v for k, v in ab.items()}))
            b = float(sch[x].b.subs({sym[k]: v for k, v in ab.items()}))
            if b == 0 or not math.isfinite(a / b):
                raise ModelError(f"{m.where(m.states[x])}: state {x} = steady: its rate's slope is 0 at the "
                                 f"initial values; give a number")
            env[x] = -a / b
            left.remove(x)
    return {x: env[x] for x in m.states}


def _eq_values(m, env, skip=()):
    """env with every equation evaluated that does not depend on the states in skip."""
    out = dict(env)
    dep = depends(m)
    for n in m.order:
        if dep[n] & set(skip):
            continue
        try:
            out[n] = evaluate(m.eqs[n].expr, out)
        except (ValueError, ZeroDivisionError, OverflowError) as e:
            raise ModelError(f"{m.where(m.eqs[n])}: {n} cannot be evaluated at the initial values ({e})") from None
    return out
