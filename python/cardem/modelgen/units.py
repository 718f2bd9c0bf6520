"""Units of the model format (docs/model-format.md): parse a unit such as
"nS/pF", "mM", "J/mol/K", "um^3" or "1/ms" into a Unit, a scale to SI times
a product of SI base dimensions with rational exponents, and the algebra
the checker needs (multiply, divide, power, compare).

Two units are the same when their dimensions are equal and their scales
agree to 1e-12 relative: mV and V are not the same unit (a sum of the two is
an error), and neither are mM and uM; nS*mV and pA are.

Prefixes: f p n u (also µ) m c k (no mega: "M" is the molar, mol/L).
"""
import re
from fractions import Fraction

_NUM = re.compile(r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")

BASE = ("m", "kg", "s", "A", "K", "mol")

# name: (scale to SI, {base: exponent})
_NAMED = {
    "m": (1.0, {"m": 1}),
    "g": (1e-3, {"kg": 1}),
    "s": (1.0, {"s": 1}),
    "A": (1.0, {"A": 1}),
    "K": (1.0, {"K": 1}),
    "mol": (1.0, {"mol": 1}),
    "L": (1e-3, {"m": 3}),
    "l": (1e-3, {"m": 3}),
    "M": (1e3, {"mol": 1, "m": -3}),                             # molar, mol/L
    "Hz": (1.0, {"s": -1}),
    "N": (1.0, {"kg": 1, "m": 1, "s": -2}),
    "Pa": (1.0, {"kg": 1, "m": -1, "s": -2}),
    "J": (1.0, {"kg": 1, "m": 2, "s": -2}),
    "W": (1.0, {"kg": 1, "m": 2, "s": -3}),
    "C": (1.0, {"A": 1, "s": 1}),
    "V": (1.0, {"kg": 1, "m": 2, "s": -3, "A": -1}),
    "F": (1.0, {"kg": -1, "m": -2, "s": 4, "A": 2}),
    "S": (1.0, {"kg": -1, "m": -2, "s": 3, "A": 2}),
    "ohm": (1.0, {"kg": 1, "m": 2, "s": -3, "A": -2}),
}
_PREFIX = {"f": 1e-15, "p": 1e-12, "n": 1e-9, "u": 1e-6, "\u00b5": 1e-6, "m": 1e-3, "c": 1e-2, "k": 1e3}


class UnitError(ValueError):
    """A unit that cannot be parsed (message says why)."""


class Unit:
    """scale (to SI) times prod(base ** exponent); immutable."""

    __slots__ = ("scale", "dims")

    def __init__(self, scale=1.0, dims=None):
        self.scale = float(scale)
        self.dims = tuple(Fraction(dims.get(b, 0)) if dims else Fraction(0) for b in BASE)

    @classmethod
    def _raw(cls, scale, dims):
        u = cls.__new__(cls)
        u.scale, u.dims = float(scale), tuple(dims)
        return u

    def __mul__(self, o):
        return Unit._raw(self.scale * o.scale, (a + b for a, b in zip(self.dims, o.dims)))

    def __truediv__(self, o):
        return Unit._raw(self.scale / o.scale, (a - b for a, b in zip(self.dims, o.dims)))

    def __pow__(self, n):
        n = Fraction(n).limit_denominator(1000)
        return Unit._raw(self.scale ** float(n), (a * n for a in self.dims))

    def same(self, o):
        """Equal dimensions and scales within 1e-12 relative."""
        return self.dims == o.dims and abs(self.scale - o.scale) <= 1e-12 * max(abs(self.scale), abs(o.scale))

    def compatible(self, o):
        """Equal dimensions (the scales may differ: a conversion factor)."""
        return self.dims == o.dims

    @property
    def dimensionless(self):
        return all(d == 0 for d in self.dims)

    def __repr__(self):
        return f"Unit({self})"

    def __str__(self):
        """A readable SI form: '1', '1e-3 m^3', 'kg m^2 s^-3 A^-1'."""
        parts = [b if e == 1 else f"{b}^{e}" for b, e in zip(BASE, self.dims) if e != 0]
        s = " ".join(parts)
        if abs(self.scale - 1.0) > 1e-12:
            s = f"{self.scale:.6g} {s}".strip()
        return s or "1"


ONE = Unit()


def _atom(tok):
    """One unit name with an optional prefix: 'mV', 'uM', 'mol', 'ms'."""
    if tok in _NAMED:
        sc, d = _NAMED[tok]
        return Unit(sc, d)
    for p, f in _PREFIX.items():
        if tok.startswith(p) and tok[len(p):] in _NAMED:
            sc, d = _NAMED[tok[len(p):]]
            return Unit(sc * f, d)
    raise UnitError(f"unknown unit '{tok}' (known: {', '.join(sorted(_NAMED))} with prefixes "
                    f"{', '.join(k for k in _PREFIX if k != chr(0xb5))})")


def parse_unit(text):
    """'nS/pF' -> Unit. Grammar: factors joined by '*', '.', ' ' or '/', each NAME[^EXP] (EXP an integer or
    a decimal, mM^1.5) or a number (1, or
    a factor such as the 60 of '60 s'); a '/' divides by the one factor after it ('J/mol/K' is
    J mol^-1 K^-1). Raises UnitError."""
    s = text.strip()
    if not s:
        raise UnitError("empty unit (use [1] for a dimensionless quantity)")
    u, i, op = ONE, 0, "*"
    while i < len(s):
        c = s[i]
        if c in " \t":
            i += 1
            continue
        if c in "*./":
            if op is not None:
                raise UnitError(f"unit '{text}': '{c}' where a unit name was expected")
            op = "/" if c == "/" else "*"
            i += 1
            continue
        if op is None:
            op = "*"        # 'mol K' as a product
        j = i
        while j < len(s) and (s[j].isalpha() or s[j] == "\u00b5"):
            j += 1
        if j == i:
            mnum = _NUM.match(s, i)
            if not mnum:
                raise UnitError(f"unit '{text}': unexpected '{s[i]}'")
            a, j = Unit(float(mnum.group())), mnum.end()     # a factor: '1', '1000 mV', '1e-3 m^3'
            if a.scale == 0.0:
                raise UnitError(f"unit '{text}': a factor of 0")
        else:
            a = _atom(s[i:j])
        if j < len(s) and s[j] == "^":
            k = j + 1
            if k < len(s) and s[k] in "+-":
                k += 1
            m = k
            while m < len(s) and (s[m].isdigit() or s[m] == "."):
                m += 1
            if m == k or s[k:m].count(".") > 1 or s[m - 1] == ".":
                raise UnitError(f"unit '{text}': '^' needs a number as its exponent (2, -1, 1.5)")
            a = a ** Fraction(s[j + 1:m])
            j = m
        u = u / a if op == "/" else u * a
        op, i = None, j
    if op is not None:
        raise UnitError(f"unit '{text}' ends with an operator")
    return u
