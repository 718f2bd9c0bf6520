"""The model format's syntax (docs/model-format.md): a tokenizer and a
recursive-descent parser from the text of a .cdm file to statements whose
expressions are small trees (Node), every token and node carrying its line
and column so that each error names FILE:LINE:COL.

A statement is one logical line: a line continues onto the next while a
bracket is open or when it ends with a binary operator or '='.
"""
import re

from ..cli import UserError


class ModelError(UserError):
    """An error in a model file, one line: 'FILE:LINE:COL: what, and what to do'."""


class Node:
    """An expression node: kind ('num', 'name', 'bin', 'neg', 'call', 'cmp', 'and', 'or', 'not'),
    its value (number, name, operator or function), children, the unit text of an annotated number,
    and its position (line, col)."""

    __slots__ = ("kind", "value", "args", "unit", "line", "col")

    def __init__(self, kind, value, args=(), unit=None, line=0, col=0):
        self.kind, self.value, self.args, self.unit, self.line, self.col = kind, value, tuple(args), unit, line, col

    def names(self):
        """Every name the expression reads (in order of first use)."""
        out = []
        stack = [self]
        while stack:
            n = stack.pop()
            if n.kind == "name" and n.value not in out:
                out.append(n.value)
            stack.extend(reversed(n.args))
        return out

    def __repr__(self):
        if self.kind == "num":
            return f"{self.value!r}" + (f" [{self.unit}]" if self.unit else "")
        if self.kind == "name":
            return self.value
        return f"{self.kind}:{self.value}({', '.join(map(repr, self.args))})"


TOKEN = re.compile(r"""
    (?P<ws>[ \t]+)
  | (?P<comment>\#[^\n]*)
  | (?P<nl>\n)
  | (?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
  | (?P<name>[A-Za-z_][A-Za-z_0-9]*)
  | (?P<str>"[^"\n]*")
  | (?P<unit>\[[^\]\n]*\])
  | (?P<op>\*\*|<=|>=|==|!=|[-+*/^(),<>=])
""", re.X)

KEYWORDS = ("model", "version", "summary", "reference", "param", "const", "state", "membrane", "input",
            "output", "in", "steady", "optional", "euler")
FUNCTIONS = {"exp": 1, "expm1": 1, "log": 1, "log10": 1, "log1p": 1, "sqrt": 1, "abs": 1, "sin": 1, "cos": 1,
             "tanh": 1, "floor": 1, "pow": 2, "min": 2, "max": 2, "if": 3}
RESERVED = set(KEYWORDS) | set(FUNCTIONS) | {"t", "dot", "and", "or", "not"}
CONTINUES = {"+", "-", "*", "/", "^", "**", "=", ",", "(", "<", ">", "<=", ">=", "==", "!=", "and", "or", "not"}


class Tok:
    __slots__ = ("kind", "text", "line", "col")

    def __init__(self, kind, text, line, col):
        self.kind, self.text, self.line, self.col = kind, text, line, col

    def __repr__(self):
        return f"{self.kind}:{self.text}@{self.line}:{self.col}"


def tokens(text, path):
    """The logical lines of text, each a list of Tok (comments and blank lines dropped)."""
    lines, cur, depth, opened = [], [], 0, []
    line, start = 1, 0
    pos = 0
    while pos < len(text):
        m = TOKEN.match(text, pos)
        if not m:
            raise ModelError(f"{path}:{line}:{pos - start + 1}: unexpected character {text[pos]!r}")
        kind, s = m.lastgroup, m.group()
        col = pos - start + 1
        pos = m.end()
        if kind == "nl":
            cont = depth > 0 or (cur and (cur[-1].text in CONTINUES and cur[-1].kind in ("op", "name")))
            if not cont and cur:
                lines.append(cur)
                cur = []
            line, start = line + 1, pos
            continue
        if kind in ("ws", "comment"):
            continue
        if s == "(":
            depth += 1
            opened.append((line, col))
        elif s == ")":
            depth -= 1
            if depth < 0:
                raise ModelError(f"{path}:{line}:{col}: ')' without its '('")
            opened.pop()
        cur.append(Tok(kind, s, line, col))
    if depth > 0:
        ln, c = opened[-1]
        raise ModelError(f"{path}:{ln}:{c}: this '(' is not closed (the file ends inside it)")
    if cur:
        lines.append(cur)
    return lines


class Stmt:
    """One statement: kind ('model', 'version', 'summary', 'reference', 'param', 'const', 'state',
    'membrane', 'input', 'output', 'eq', 'dot'), name, and its parts (fields set by the parser)."""

    def __init__(self, kind, name, line, col, **kw):
        self.kind, self.name, self.line, self.col = kind, name, line, col
        self.value = self.unit = self.range = self.doc = self.expr = None
        self.optional = self.euler = False
        self.unit_line = None
        self.__dict__.update(kw)


class _Parser:
    def __init__(self, toks, path):
        self.t, self.i, self.path = toks, 0, path

    # -- helpers
    def err(self, msg, tok=None):
        tok = tok or self.peek() or self.t[-1]
        return ModelError(f"{self.path}:{tok.line}:{tok.col}: {msg}")

    def peek(self, k=0):
        return self.t[self.i + k] if self.i + k < len(self.t) else None

    def at(self, text):
        p = self.peek()
        return p is not None and p.text == text and p.kind in ("op", "name")

    def take(self, text=None, kind=None, what=None):
        p = self.peek()
        if p is None:
            last = self.t[-1]
            raise ModelError(f"{self.path}:{last.line}:{last.col + len(last.text)}: the statement ends where "
                             f"{what or repr(text) or kind} was expected")
        if (text is not None and p.text != text) or (kind is not None and p.kind != kind):
            raise self.err(f"expected {what or repr(text) or kind}, found {p.text!r}", p)
        self.i += 1
        return p

    def done(self):
        p = self.peek()
        if p is not None:
            raise self.err(f"unexpected {p.text!r} after the end of the statement", p)

    def name(self, what):
        p = self.take(kind="name", what=what)
        if p.text in RESERVED:
            raise self.err(f"'{p.text}' is reserved and cannot be {what}", p)
        return p

    # -- numbers with a sign (declarations)
    def signed_number(self, what):
        neg = False
        if self.at("-") or self.at("+"):
            neg = self.take().text == "-"
        if self.at("inf"):
            self.take()
            return float("-inf") if neg else float("inf")
        p = self.take(kind="num", what=what)
        v = float(p.text)
        return -v if neg else v

    def unit(self, what="a unit in brackets, e.g. [mV] or [1]"):
        p = self.take(kind="unit", what=what)
        return p.text[1:-1].strip(), p.line

    def tail(self, st):
        """[in [MIN, MAX]] [euler] ["doc"] at the end of a declaration (euler: states only)."""
        if self.at("in"):
            self.take()
            tok = self.peek()
            if tok is None or tok.kind != "unit":
                raise self.err("'in' needs a range [MIN, MAX], e.g. in [0, 1]")
            self.take()
            body = tok.text[1:-1]
            parts = [x.strip() for x in body.split(",")]
            if len(parts) != 2:
                raise self.err(f"range [{body}] must be [MIN, MAX]", tok)
            try:
                lo, hi = (float(x) for x in parts)
            except ValueError:
                raise self.err(f"range [{body}]: MIN and MAX must be numbers (or -inf, inf)", tok) from None
            if not lo <= hi:
                raise self.err(f"range [{body}]: MIN must not exceed MAX", tok)
            st.range = (lo, hi)
        if self.at("euler"):
            tok = self.take()
            if st.kind != "state":
                raise self.err("'euler' belongs to a state (step it by forward Euler)", tok)
            st.euler = True
        if self.peek() is not None and self.peek().kind == "str":
            st.doc = self.take().text[1:-1]
        self.done()

    # -- statements
    def statement(self):
        first = self.peek()
        kw = first.text if first.kind == "name" else None
        if kw in ("model", "membrane"):
            self.take()
            n = self.name("the model's name" if kw == "model" else "the membrane potential's state")
            self.done()
            return Stmt(kw, n.text, first.line, first.col)
        if kw in ("version", "summary", "reference"):
            self.take()
            s = self.take(kind="str", what=f'the {kw} in double quotes, e.g. {kw} "..."')
            self.done()
            return Stmt(kw, None, first.line, first.col, value=s.text[1:-1])
        if kw in ("param", "const", "state"):
            self.take()
            n = self.name(f"a {kw}'s name")
            self.take("=", what=f"'=' and the {kw}'s value")
            st = Stmt(kw, n.text, n.line, n.col)
            if kw == "state" and self.at("steady"):
                self.take()
                st.value = "steady"
            else:
                st.value = self.signed_number(f"the {kw}'s value (a number)")
            st.unit, st.unit_line = self.unit()
            if kw == "const" and self.at("in"):
                raise self.err("a const has no range (it cannot be set); make it a param to give one")
            self.tail(st)
            return st
        if kw == "input":
            self.take()
            n = self.name("the input field's name")
            st = Stmt("input", n.text, n.line, n.col)
            st.unit, st.unit_line = self.unit()
            if self.at("optional"):
                self.take()
                st.optional = True
            if self.peek() is not None and self.peek().kind == "str":
                st.doc = self.take().text[1:-1]
            self.done()
            return st
        if kw == "output":
            self.take()
            n = self.take(kind="name", what="the output field's name")
            st = Stmt("output", n.text, n.line, n.col)
            st.unit, st.unit_line = self.unit()
            self.take("=", what="'=' and the field's value")
            st.expr = self.expr()
            if self.peek() is not None and self.peek().kind == "str":
                st.doc = self.take().text[1:-1]
            self.done()
            return st
        if kw == "dot":
            self.take()
            self.take("(", what="'(' after dot: dot(x) = ...")
            n = self.take(kind="name", what="the state inside dot( )")
            self.take(")", what="')'")
            self.take("=", what="'=' and the state's rate")
            st = Stmt("dot", n.text, first.line, first.col)
            st.expr = self.expr()
            self.eq_tail(st)
            return st
        if first.kind == "name" and self.peek(1) is not None and self.peek(1).text == "=":
            n = self.name("an equation's variable")
            self.take("=")
            st = Stmt("eq", n.text, n.line, n.col)
            st.expr = self.expr()
            self.eq_tail(st)
            return st
        raise self.err(f"a statement starts with a keyword ({', '.join(KEYWORDS[:10])}), dot(x) = ... or "
                       f"NAME = ..., not {first.text!r}", first)

    def eq_tail(self, st):
        if self.peek() is not None and self.peek().kind == "unit":
            st.unit, st.unit_line = self.unit()
        if self.peek() is not None and self.peek().kind == "str":
            st.doc = self.take().text[1:-1]
        self.done()

    # -- expressions, lowest precedence first
    def expr(self):
        return self.or_()

    def or_(self):
        a = self.and_()
        while self.at("or"):
            p = self.take()
            a = Node("or", "or", (a, self.and_()), line=p.line, col=p.col)
        return a

    def and_(self):
        a = self.not_()
        while self.at("and"):
            p = self.take()
            a = Node("and", "and", (a, self.not_()), line=p.line, col=p.col)
        return a

    def not_(self):
        if self.at("not"):
            p = self.take()
            return Node("not", "not", (self.not_(),), line=p.line, col=p.col)
        return self.cmp()

    def cmp(self):
        a = self.add()
        p = self.peek()
        if p is not None and p.kind == "op" and p.text in ("<", "<=", ">", ">=", "==", "!="):
            self.take()
            a = Node("cmp", p.text, (a, self.add()), line=p.line, col=p.col)
            q = self.peek()
            if q is not None and q.kind == "op" and q.text in ("<", "<=", ">", ">=", "==", "!="):
                raise self.err("chained comparison: write a < b and b < c", q)
        return a

    def add(self):
        a = self.mul()
        while self.peek() is not None and self.peek().kind == "op" and self.peek().text in "+-":
            p = self.take()
            a = Node("bin", p.text, (a, self.mul()), line=p.line, col=p.col)
        return a

    def mul(self):
        a = self.unary()
        while self.peek() is not None and self.peek().kind == "op" and self.peek().text in ("*", "/"):
            p = self.take()
            a = Node("bin", p.text, (a, self.unary()), line=p.line, col=p.col)
        return a

    def unary(self):
        if self.at("-") or self.at("+"):
            p = self.take()
            a = self.unary()
            return a if p.text == "+" else Node("neg", "-", (a,), line=p.line, col=p.col)
        return self.power()

    def power(self):
        a = self.atom()
        if self.at("^") or self.at("**"):
            p = self.take()
            b = self.unary()     # right-associative; -x^2 is -(x^2), x^-2 is x^(-2)
            return Node("bin", "^", (a, b), line=p.line, col=p.col)
        return a

    def atom(self):
        p = self.peek()
        if p is None:
            last = self.t[-1]
            raise ModelError(f"{self.path}:{last.line}:{last.col + len(last.text)}: the expression ends too soon")
        if p.kind == "num":
            self.take()
            unit = None
            if self.peek() is not None and self.peek().kind == "unit":
                unit = self.take().text[1:-1].strip()
            return Node("num", float(p.text), unit=unit, line=p.line, col=p.col)
        if p.kind == "op" and p.text == "(":
            self.take()
            a = self.expr()
            self.take(")", what="')'")
            return a
        if p.kind == "name":
            self.take()
            if p.text in FUNCTIONS:
                self.take("(", what=f"'(' after {p.text}")
                args = [self.expr()]
                while self.at(","):
                    self.take()
                    args.append(self.expr())
                self.take(")", what="')'")
                if len(args) != FUNCTIONS[p.text]:
                    raise self.err(f"{p.text}() takes {FUNCTIONS[p.text]} argument(s), not {len(args)}", p)
                return Node("call", p.text, args, line=p.line, col=p.col)
            if p.text in RESERVED and p.text != "t":
                raise self.err(f"'{p.text}' cannot be used in an expression", p)
            return Node("name", p.text, line=p.line, col=p.col)
        raise self.err(f"expected a number, a name or '(', found {p.text!r}", p)


def parse(text, path="<model>"):
    """The statements of a model's text (list of Stmt). Raises ModelError."""
    out = []
    for toks in tokens(text, path):
        p = _Parser(toks, path)
        out.append(p.statement())
    return out
