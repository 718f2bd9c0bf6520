"""Singular points of a model's rate expressions (docs/model-format.md,
"Singular points"): every quotient of an equation whose denominator depends
on the membrane potential V alone (with numbers and constants) is searched
for real zeros of the denominator in -250..250 mV. Where the numerator
vanishes too (0/0, e.g. alpha_m = 0.32 (V + 47.13) / (1 - exp(-0.1 (V + 47.13)))
at -47.13 mV) the point is removable: the quotient is replaced within a
window |V - V0| < w by its Taylor polynomial to second order about V0 (sympy's
series), w chosen where the largest relative error of the guarded quotient
is least: the direct form's cancellation error (which grows as V nears V0)
against the polynomial's truncation error (which grows away from it), both
measured against a 40-digit evaluation (_window). Where it does not, the point is
a pole, reported and left as written (the model is not defined there).
Denominators that depend on parameters are reported as not searched.
"""
import math

import sympy

from . import analysis

V_RANGE_MV = (-250.0, 250.0)


class Point:
    """One singular point: the equation, its line, the quotient node, V0 (mV), removable or a pole, the
    Taylor coefficients c0..c2 and the window (mV) of a removable one."""

    def __init__(self, eq, line, node, v0, removable, coeffs=None, window=None):
        self.eq, self.line, self.node, self.v0, self.removable = eq, line, node, v0, removable
        self.coeffs, self.window = coeffs, window

    def describe(self):
        if self.removable:
            return (f"{self.eq} (line {self.line}): 0/0 at V = {self.v0:.10g} mV, limit {self.coeffs[0]:.10g}; "
                    f"Taylor polynomial within {self.window:.3g} mV (largest relative error "
                    f"{self.max_rel_error:.2g})")
        return f"{self.eq} (line {self.line}): pole at V = {self.v0:.10g} mV (not removable; left as written)"


def _quotients(node, out):
    if node.kind == "bin" and node.value == "/":
        out.append(node)
    for a in node.args:
        _quotients(a, out)
    return out


def _roots(D, Vs):
    """Real zeros of D(V) in V_RANGE_MV: exact ones from sympy's solveset where it finds them (D with its
    numbers as rationals), else floats from sign changes on a 0.01 mV grid refined by bisection."""
    lo, hi = V_RANGE_MV
    out = []
    try:
        sol = sympy.solveset(D, Vs, domain=sympy.Interval(lo, hi))
        if isinstance(sol, sympy.FiniteSet):
            return sorted(sol, key=float)
    except (NotImplementedError, TypeError, ValueError):
        pass
    f = sympy.lambdify(Vs, D, "math")
    n = int((hi - lo) / 0.01)
    prev = None
    for i in range(n + 1):
        v = lo + i * 0.01
        try:
            y = f(v)
        except (OverflowError, ZeroDivisionError, ValueError):
            prev = None
            continue
        if y == 0.0:
            out.append(v)
        elif prev is not None and (prev[1] < 0) != (y < 0):
            a, b = prev[0], v
            fa = prev[1]
            for _ in range(80):
                c = 0.5 * (a + b)
                fc = f(c)
                if (fa < 0) == (fc < 0):
                    a, fa = c, fc
                else:
                    b = c
            out.append(0.5 * (a + b))
        prev = (v, y)
    return out


def _window(q, Vs, v0, coeffs):
    """(w, E): the window |V - V0| < w of the Taylor polynomial that minimises the largest relative error of
    the guarded quotient near V0, measured on 1e-9..1 mV from V0 (both sides) against a 40-digit evaluation:
    the direct formula in doubles (math, as C's libm) outside the window, the polynomial inside; E that
    largest error."""
    direct = sympy.lambdify(Vs, q, "math")
    v0f = float(v0)
    deltas = [10.0 ** (-9 + 0.1 * i) for i in range(91)]
    rows = []      # (delta, taylor error, direct error), each the worse of the two sides
    for d in deltas:
        et = ed = 0.0
        for sgn in (1.0, -1.0):
            v = v0f + sgn * d
            exact = float(sympy.N(q.subs(Vs, sympy.Rational(repr(v))), 40))
            if exact == 0.0:
                continue
            x = v - v0f
            taylor = coeffs[0] + x * (coeffs[1] + x * coeffs[2])
            try:
                dv = direct(v)
            except (ZeroDivisionError, OverflowError, ValueError):
                dv = float("inf")
            et = max(et, abs(taylor - exact) / abs(exact))
            ed = max(ed, abs(dv - exact) / abs(exact) if math.isfinite(dv) else float("inf"))
        rows.append((d, et, ed))
    best = None
    for i in range(len(rows) + 1):
        inside = max((r[1] for r in rows[:i]), default=0.0)
        outside = max((r[2] for r in rows[i:]), default=0.0)
        e = max(inside, outside)
        if best is None or e < best[1]:
            best = (rows[i][0] if i < len(rows) else rows[-1][0], e)
    return best


def find(m):
    """[Point] of the model (membrane potential needed; none without one), and [str] notes of quotients
    whose denominators depend on parameters or other states (not searched)."""
    if m.membrane is None:
        return [], []
    Vn = m.membrane.name
    sym = analysis.symbols(m)
    Vs = sym[Vn]
    consts = {sym[c]: sympy.Rational(repr(st.value)) for c, st in m.consts.items()}
    points, notes = [], []
    for name in m.order:
        st = m.eqs[name]
        for q in _quotients(st.expr, []):
            D = analysis.to_sympy(q.args[1], sym, rational=True).subs(consts)
            if not D.has(Vs):
                continue
            other = {str(s) for s in D.free_symbols} - {Vn}
            if other:
                if other & set(m.params) and not other & (set(m.states) | set(m.eqs) | set(m.inputs)):
                    notes.append(f"{name} (line {st.line}): a denominator depends on parameters "
                                 f"{', '.join(sorted(other))}: its zeros are not searched")
                continue
            N = analysis.to_sympy(q.args[0], sym, rational=True).subs(consts)
            if N.free_symbols - {Vs}:
                continue
            x = sympy.Symbol("x_", real=True)
            for v0 in _roots(D, Vs):
                dD = float(sympy.diff(D, Vs).subs(Vs, v0))
                exact = isinstance(v0, sympy.Basic) and v0.is_Rational
                n0 = sympy.simplify(N.subs(Vs, v0)) if exact else None
                if not exact or n0 != 0 or dD == 0.0:
                    removable = False
                    if not exact:   # a float zero: removable when the numerator is zero to rounding
                        removable = abs(float(N.subs(Vs, v0))) < 1e-12 * max(1.0, abs(float(
                            N.subs(Vs, float(v0) + 1.0 / max(abs(dD), 1e-30)))))
                    if not removable:
                        points.append(Point(name, st.line, q, float(v0), False))
                        continue
                try:
                    ser = sympy.series((N / D).subs(Vs, v0 + x), x, 0, 3).removeO()
                    coeffs = [float(ser.coeff(x, k)) for k in range(3)]
                except (NotImplementedError, ValueError, TypeError):
                    coeffs = [float("nan")] * 3
                if not all(math.isfinite(c) for c in coeffs):
                    notes.append(f"{name} (line {st.line}): 0/0 at V = {float(v0):.10g} mV whose limit sympy "
                                 f"could not expand: left as written")
                    continue
                w, err = _window(N / D, Vs, v0, coeffs)
                p = Point(name, st.line, q, float(v0), True, coeffs, w)
                p.max_rel_error = err
                points.append(p)
    return points, notes
