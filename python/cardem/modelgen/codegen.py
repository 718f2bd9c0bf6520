"""The C source of a cardem ionic module from a checked model (docs/model-format.md,
"The generated module"), against include/cardem/module.h (ABI 1.4).

What it writes: the parameter table (the model's params, then `scheme`), the
field table (inputs, Vm from the membrane state, outputs), the states as
structure-of-arrays with their ranges (state_range), and a step over a range
of cells that evaluates the equations in the checker's order and advances each
state by Rush-Larsen (when its rate is linear in itself and scheme is rl) or
forward Euler, all from the values at the start of the step; the outputs are
then evaluated at the new states. Equations of parameters alone are computed
once, in create.
"""
import hashlib
import os

from sympy.printing.c import C99CodePrinter

from . import analysis, singular
from .model import ModelError, show

GENERATOR = "cardem-modelgen 0.1"

C_RESERVED = set("""auto break case char const continue default do double else enum extern float for goto if inline int
long register restrict return short signed sizeof static struct switch typedef union unsigned void volatile while
_Bool _Complex _Imaginary NULL exp expm1 log log10 log1p sqrt fabs floor sin cos tanh pow fmin fmax y0 y1 yn j0 j1
jn gamma lgamma tgamma erf erfc exp2 log2 cbrt hypot round trunc ceil fmod remainder nan signbit isnan isinf
isfinite M_PI in out p k n i c t dt host hctx cells x y l fe s i0 begin end arg inst ctx ok""".split())


def cname(name):
    """A C identifier for a model name (suffix _ where it would clash with C or the generated code)."""
    return name + "_" if name in C_RESERVED else name


def cnum(v):
    s = repr(float(v))
    if s in ("inf", "-inf"):
        return "INFINITY" if s == "inf" else "-INFINITY"
    return s if any(ch in s for ch in ".en") else s + ".0"


# C precedence of the printed forms (higher binds tighter)
_PREC = {"||": 1, "&&": 2, "cmp": 3, "+": 4, "-": 4, "*": 5, "/": 5, "neg": 6, "atom": 7}


def cexpr(node, names, guards=None, sel=False):
    """C text of an expression node with the brackets C needs; names maps a model name to its C spelling;
    guards maps id() of a quotient node with a removable singular point to its singular.Point; sel: write
    each if() and guard as cdm_sel(c, a, b), which evaluates both branches (so a vector loop has no
    branch), instead of c ? a : b."""
    return _cx(node, names, guards or {}, sel)[0]


def _cx(node, names, guards, sel):
    """(text, precedence) of a node."""
    k = node.kind
    if k == "bin" and node.value == "/" and id(node) in guards:
        p = guards[id(node)]
        del guards[id(node)]            # print the quotient itself below, once
        direct = _cx(node, names, guards, sel)[0]
        guards[id(node)] = p
        V = names[p.vname]
        d = f"{V} + {cnum(-p.v0)}" if p.v0 < 0 else f"{V} - {cnum(p.v0)}"
        c0, c1, c2 = (cnum(c) if c >= 0 else f"({cnum(c)})" for c in p.coeffs)
        near, poly = f"fabs({d}) < {cnum(p.window)}", f"{c0} + ({d}) * ({c1} + ({d}) * {c2})"
        return (f"cdm_sel({near}, {poly}, {direct})" if sel else f"({near} ? {poly} : {direct})"), _PREC["atom"]
    if k == "num":
        t = cnum(node.value)
        return (t, _PREC["neg"]) if t.startswith("-") else (t, _PREC["atom"])
    if k == "name":
        return names[node.value], _PREC["atom"]
    if k == "neg":
        t, p = _cx(node.args[0], names, guards, sel)
        return "-" + (t if p > _PREC["neg"] else f"({t})"), _PREC["neg"]
    if k == "bin" and node.value == "^":
        b, e = (_cx(a, names, guards, sel)[0] for a in node.args)
        return f"pow({b}, {e})", _PREC["atom"]
    if k in ("bin", "cmp", "and", "or"):
        op = {"and": "&&", "or": "||"}.get(k, node.value)
        me = _PREC["cmp"] if k == "cmp" else _PREC[op]
        (lt, lp), (rt, rp) = _cx(node.args[0], names, guards, sel), _cx(node.args[1], names, guards, sel)
        lt = lt if lp >= me and not (k == "cmp" and lp == me) else f"({lt})"
        # a right operand of equal precedence keeps its brackets for - and / (and always for comparisons)
        rt = rt if rp > me or (rp == me and op in ("+", "*", "&&", "||")) else f"({rt})"
        return f"{lt} {op} {rt}", me
    if k == "call":
        f = node.value
        a = [_cx(x, names, guards, sel)[0] for x in node.args]
        if f == "if":
            return (f"cdm_sel({a[0]}, {a[1]}, {a[2]})" if sel else f"({a[0]} ? {a[1]} : {a[2]})"), _PREC["atom"]
        f = {"abs": "fabs", "min": "fmin", "max": "fmax"}.get(f, f)
        return f"{f}({', '.join(a)})", _PREC["atom"]
    if k == "not":
        t, p = _cx(node.args[0], names, guards, sel)
        return "!" + (t if p >= _PREC["neg"] else f"({t})"), _PREC["neg"]
    raise ValueError(k)


class _Printer(C99CodePrinter):
    """sympy's C99 printer with the model's C names for its symbols."""

    def __init__(self, names):
        super().__init__()
        self._names = names

    def _print_Symbol(self, expr):
        return self._names.get(str(expr), str(expr))


def c_of_sympy(e, names):
    return _Printer(names).doprint(e)


def cstr(s):
    return '"' + (s or "").replace("\\", "\\\\").replace('"', '\\"') + '"'


def generate(m, name=None, source_path=None):
    """(C source text, report dict) of the module for checked model m."""
    name = name or m.name
    if "t" in _all_names(m):
        st = next(st for st in list(m.eqs.values()) + list(m.dots.values()) + m.outputs if "t" in st.expr.names())
        raise ModelError(f"{m.where(st)}: the generator does not take the time t yet (a stimulus comes from the "
                         f"pipeline's stimuli, read as an input such as I_stim)")
    sch = analysis.schemes(m)
    init = analysis.initial_values(m, sch)
    dep = analysis.depends(m)
    points, sing_notes = singular.find(m)
    guards = {}
    for p in points:
        if p.removable:
            p.vname = m.membrane.name
            guards[id(p.node)] = p
    names = {n: cname(n) for n in ["t"] + list(m.params) + list(m.consts) + list(m.states) + list(m.inputs)
             + list(m.eqs)}
    # equations of parameters and constants alone: once, in create
    fixed = [n for n in m.order if not dep[n] and not _reads_input_or_t(m, n)]
    percell = [n for n in m.order if n not in fixed]
    params = list(m.params)
    states = list(m.states)
    src_text = open(m.path, "rb").read() if os.path.exists(m.path) else b""
    digest = hashlib.sha1(src_text).hexdigest()
    rel = source_path or m.path
    L = []
    w = L.append
    w(f"/* {name}: generated by {GENERATOR} from {rel} (sha1 {digest}).")
    w(" * Do not edit: change the model file and generate again (docs/model-format.md).")
    w(" *")
    w(f" * {m.summary}")
    w(f" * Reference: {m.reference}")
    w(" *")
    w(" * Schemes (scheme: rl):")
    for x in states:
        w(f" *   {x}: " + ("Rush-Larsen (linear in itself)" if sch[x].kind == "rl" else
                           f"forward Euler ({sch[x].why})"))
    if points or sing_notes:
        w(" * Singular points (docs/model-format.md, \"Singular points\"):")
        for p in points:
            w(" *   " + p.describe())
        for n in sing_notes:
            w(" *   " + n)
    w(" * scheme: fe steps every state by forward Euler. Everything from the values at the start of the step;")
    w(" * the outputs at the end of it. */")
    w("#include <cardem/module.h>")
    w("")
    w("#include <math.h>")
    w("#include <stdlib.h>")
    w("#include <string.h>")
    w("")
    w("/* c ? a : b with both a and b evaluated: a branch-free select the vector loop can take. */")
    w("static inline double cdm_sel(int c, double a, double b) { return c ? a : b; }")
    w("")
    w("/* The vector kernel: clones for AVX-512, AVX2 and the baseline where GCC and glibc's libmvec give them")
    w(" * (x86-64 Linux); the simd attribute tells GCC that libmvec has vector versions of these functions. */")
    w("#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && !defined(__clang__) && \\")
    w("    !defined(CDM_NO_MVEC)")
    w("#define CDM_MVEC __attribute__((simd(\"notinbranch\")))")
    w("#define CDM_CLONES __attribute__((target_clones(\"arch=skylake-avx512\", \"arch=haswell\", \"default\")))")
    w("extern double exp(double) CDM_MVEC;")
    w("extern double log(double) CDM_MVEC;")
    w("extern double pow(double, double) CDM_MVEC;")
    w("extern double expm1(double) CDM_MVEC;")
    w("extern double log1p(double) CDM_MVEC;")
    w("#else")
    w("#define CDM_CLONES")
    w("#endif")
    w("/* With -fopenmp-simd -DCDM_OPENMP_SIMD (cardem_generated_module in modules/ionic/CMakeLists.txt, with")
    w(" * -fno-math-errno -fno-trapping-math, which change no value) the lanes loop is vectorised; without, it is")
    w(" * a plain loop and the module gives the same results more slowly. */")
    w("#ifdef CDM_OPENMP_SIMD")
    w("#define CDM_SIMD_LOOP _Pragma(\"omp simd\")")
    w("#else")
    w("#define CDM_SIMD_LOOP")
    w("#endif")
    w("")
    # parameters
    w("enum {")
    for p in params:
        w(f"    P_{p},")
    w("    P_SCHEME,")
    w("    P_SIMD,")
    w("    P_COUNT")
    w("};")
    w("")
    w("static const cardem_param_decl params[P_COUNT] = {")
    for p in params:
        st = m.params[p]
        lo, hi = st.range if st.range else (float("-inf"), float("inf"))
        doc = st.doc or f"{p} of the model ({os.path.basename(rel)}:{st.line})"
        w(f"    [P_{p}] = {{{cstr(p)}, CARDEM_PARAM_REAL, {cnum(st.value)}, {cstr(st.unit)}, {cnum(lo)}, "
          f"{cnum(hi)}, {cstr(doc)}, NULL}},")
    w("    [P_SCHEME] = {\"scheme\", CARDEM_PARAM_CHOICE, 0, \"1\", 0, 1,")
    w("                  \"rl: Rush-Larsen for the states linear in themselves, forward Euler for the rest; "
      "fe: forward Euler for all\", \"rl|fe\"},")
    w("    [P_SIMD] = {\"simd\", CARDEM_PARAM_CHOICE, 1, \"1\", 0, 1,")
    w("                \"off: one cell at a time; auto: the vector kernel, 8 cells at a time on the widest vectors the "
      "CPU has (libmvec; within rounding of off, and the same bits whatever the thread count)\", \"off|auto\"},")
    w("};")
    w("")
    # fields
    fields = []
    for n, st in m.inputs.items():
        fields.append((n, st.unit, "CARDEM_FIELD_READ_OPTIONAL" if st.optional else "CARDEM_FIELD_READ",
                       st.doc or f"input {n} of the model" + (" (zero where no module writes it)"
                                                              if st.optional else "")))
    outs = []
    if m.membrane:
        outs.append(("Vm", "mV", f"membrane potential (state {m.membrane.name})", None))
    for o in m.outputs:
        outs.append((o.name, o.unit, o.doc or f"output {o.name} of the model", o))
    for n, unit, doc, _ in outs:
        fields.append((n, unit, "CARDEM_FIELD_WRITE", doc))
    w("static const cardem_field_decl fields[] = {")
    for n, unit, acc, doc in fields:
        w(f"    {{{cstr(n)}, {cstr(unit)}, {acc}, {cstr(doc)}}},")
    w("};")
    w("")
    w("enum {")
    for x in states:
        w(f"    S_{x},")
    w("    N_STATES")
    w("};")
    w("static const char *const state_names[N_STATES] = {" + ", ".join(cstr(x) for x in states) + "};")
    w("static const char *const state_units[N_STATES] = {" + ", ".join(cstr(m.states[x].unit) for x in states)
      + "};")
    w("static const double state_init[N_STATES] = {" + ", ".join(cnum(init[x]) for x in states) + "};")
    rng = [m.states[x].range for x in states]
    w("static const int state_bounded[N_STATES] = {" + ", ".join("1" if r else "0" for r in rng) + "};")
    w("static const double state_min[N_STATES] = {" + ", ".join(cnum(r[0]) if r else "0.0" for r in rng) + "};")
    w("static const double state_max[N_STATES] = {" + ", ".join(cnum(r[1]) if r else "0.0" for r in rng) + "};")
    w("")
    # instance
    w("typedef struct {")
    w("    const cardem_host *host;")
    w("    void *hctx;")
    w("    size_t n;")
    w("    size_t *cells;")
    w("    double *y[N_STATES];")
    w("    double *store;")
    w("    double p[P_COUNT];")
    for n in fixed:
        w(f"    double {names[n]}; /* {n} [{_unit_text(m, n)}], fixed by the parameters */")
    w("    int scheme; /* 0 rl, 1 fe */")
    w("    int simd;   /* 1: the vector kernel (model_lanes) */")
    w("    double dt_ms;")
    w("    double dt_max_ms; /* the forward-Euler bound of V (INFINITY when V is not stepped by it) */")
    for n in m.inputs:
        w(f"    const double *in_{n};")
    for n, _, _, _ in outs:
        w(f"    double *out_{n};")
    w("} model_inst;")
    w("")
    # create
    w("static void model_destroy(void *inst)")
    w("{")
    w("    model_inst *in = inst;")
    w("    if (!in)")
    w("        return;")
    w("    free(in->store);")
    w("    free(in->cells);")
    w("    free(in);")
    w("}")
    w("")
    vn = m.membrane.name if m.membrane else None
    if vn:
        need_v = _closure(m, [m.dots[vn].expr], percell)
        used_v = _reads([m.eqs[n].expr for n in need_v] + [m.dots[vn].expr])
        w("/* dV/dt of one cell with states y and every input 0: for the forward-Euler bound of V (model_dt_max). */")
        w("static double model_dVdt(const model_inst *in, const double y[N_STATES])")
        w("{")
        w("    (void)in;")
        _locals_params(m, w, names, "in->p", used_v)
        _locals_fixed(w, names, fixed, used_v)
        _locals_states(m, w, names, states, None, "", used_v, indent="    ", src=lambda x: f"y[S_{x}]")
        for n in m.inputs:
            if n in used_v:
                w(f"    const double {names[n]} = 0.0;")
        for n in need_v:
            w(f"    const double {names[n]} = {cexpr(m.eqs[n].expr, names, guards)};")
        w(f"    return {cexpr(m.dots[vn].expr, names, guards)};")
        w("}")
        w("")
        w("/* The forward-Euler bound of V (ms): 1 / the largest -d(dV/dt)/dV over -120..60 mV (every 0.5 mV, central")
        w(" * differences of 1e-4 mV) with every state of range [0, 1] (the gates) at 1, i.e. all channels open, and")
        w(" * the other states at their initial values; the largest slope of a conductance model is its total")
        w(" * conductance with every gate open. INFINITY where no slope is positive. *at_mV: where it is largest. */")
        w("static double model_dt_max(const model_inst *in, double *at_mV)")
        w("{")
        w("    double y[N_STATES];")
        w("    for (int s = 0; s < N_STATES; s++)")
        w("        y[s] = state_bounded[s] && state_min[s] == 0.0 && state_max[s] == 1.0 ? 1.0 : state_init[s];")
        w("    double worst = 0.0;")
        w("    *at_mV = NAN;")
        w("    for (int k = 0; k <= 360; k++) {")
        w("        const double V = -120.0 + 0.5 * k, h = 1e-4;")
        w(f"        y[S_{vn}] = V + h;")
        w("        const double f1 = model_dVdt(in, y);")
        w(f"        y[S_{vn}] = V - h;")
        w("        const double f0 = model_dVdt(in, y);")
        w("        const double slope = -(f1 - f0) / (2.0 * h);")
        w("        if (slope > worst) {")
        w("            worst = slope;")
        w("            *at_mV = V;")
        w("        }")
        w("    }")
        w("    return worst > 0.0 ? 1.0 / worst : INFINITY;")
        w("}")
        w("")
    w("static int model_create(const cardem_module_ctx *ctx, void **out)")
    w("{")
    w("    *out = NULL;")
    w("    if (!(ctx->dt_ms > 0.0))")
    w("        return ctx->host->error(ctx->hctx, CARDEM_EUNSTABLE, \"dt_ms = %g: the step must be positive\", "
      "ctx->dt_ms);")
    w("    model_inst *in = calloc(1, sizeof *in);")
    w("    const size_t n_alloc = ctx->n_cells ? ctx->n_cells : 1;")
    w("    if (!in || !(in->cells = malloc(n_alloc * sizeof *in->cells)) ||")
    w("        !(in->store = malloc(n_alloc * N_STATES * sizeof *in->store))) {")
    w("        model_destroy(in);")
    w("        return ctx->host->error(ctx->hctx, CARDEM_ENOMEM, \"out of memory for %zu cells\", ctx->n_cells);")
    w("    }")
    w("    in->host = ctx->host;")
    w("    in->hctx = ctx->hctx;")
    w("    in->n = ctx->n_cells;")
    w("    in->dt_ms = ctx->dt_ms;")
    w("    memcpy(in->p, ctx->params, sizeof in->p);")
    w("    in->scheme = (int)ctx->params[P_SCHEME];")
    w("    in->simd = (int)ctx->params[P_SIMD] == 1;")
    w("    if (in->n)")
    w("        memcpy(in->cells, ctx->cells, in->n * sizeof *in->cells);")
    if fixed:
        w("    {")
        _locals_params(m, w, names, "in->p", _reads([m.eqs[n].expr for n in fixed]), indent="        ")
        for n in fixed:
            w(f"        const double {names[n]} = {cexpr(m.eqs[n].expr, names, guards)};")
            w(f"        in->{names[n]} = {names[n]};")
        w("    }")
    if vn:
        w("    in->dt_max_ms = INFINITY;")
        w(f"    if (in->scheme == 1 || {1 if sch[vn].kind == 'fe' else 0}) {{ /* V by forward Euler */")
        w("        double at_mV;")
        w("        in->dt_max_ms = model_dt_max(in, &at_mV);")
        w("        if (ctx->dt_ms > in->dt_max_ms) {")
        w("            const double bound = in->dt_max_ms;")
        w("            model_destroy(in);")
        w("            return ctx->host->error(ctx->hctx, CARDEM_EUNSTABLE,")
        w(f"                                    \"dt_ms = %g exceeds %.4g ms, the forward-Euler bound of {vn} \"")
        w("                                    \"(1 / its largest slope, at %g mV with every gate open); set dt (or \"")
        w("                                    \"every) \"")
        w("                                    \"so that dt_ms <= %.4g\", ctx->dt_ms, bound, at_mV, bound);")
        w("        }")
        w("    }")
    w("    for (int s = 0; s < N_STATES; s++) {")
    w("        in->y[s] = in->store + (size_t)s * n_alloc;")
    w("        for (size_t c = 0; c < in->n; c++)")
    w("            in->y[s][c] = state_init[s];")
    w("    }")
    w("    *out = in;")
    w("    return CARDEM_OK;")
    w("}")
    w("")
    # the outputs of cell i at its current state
    need_out = _closure(m, [o.expr for _, _, _, o in outs if o is not None], percell)
    w("/* The outputs of cell i (population index) from its current state. */")
    w("static void model_outputs(model_inst *in, size_t i)")
    w("{")
    w("    const size_t c = in->cells[i];")
    w("    (void)c;")
    if any(o is not None for _, _, _, o in outs):
        used = _reads([m.eqs[n].expr for n in need_out] + [o.expr for _, _, _, o in outs if o is not None])
        _locals_params(m, w, names, "in->p", used)
        _locals_fixed(w, names, fixed, used)
        _locals_states(m, w, names, states, "in->y", "i", used)
        _locals_inputs(m, w, names, "c", used)
        for n in need_out:
            w(f"    const double {names[n]} = {cexpr(m.eqs[n].expr, names, guards)};")
    for n, _, _, o in outs:
        if o is None:
            w(f"    in->out_Vm[c] = in->y[S_{m.membrane.name}][i];")
        else:
            w(f"    in->out_{n}[c] = {cexpr(o.expr, names, guards)};")
    w("}")
    w("")
    # init
    w("static int model_init(void *inst)")
    w("{")
    w("    model_inst *in = inst;")
    w("    int ok = 1;")
    for n, st in m.inputs.items():
        w(f"    in->in_{n} = in->host->field_in(in->hctx, {cstr(n)});")
        if not st.optional:
            w(f"    ok = ok && in->in_{n};")
    for n, _, _, _ in outs:
        w(f"    ok = (in->out_{n} = in->host->field_out(in->hctx, {cstr(n)})) && ok;")
    w("    if (!ok)")
    w("        return CARDEM_ELINK;")
    w("    for (size_t i = 0; i < in->n; i++)")
    w("        model_outputs(in, i);")
    w("    return CARDEM_OK;")
    w("}")
    w("")
    # step: the equations and the update of one cell, written once for the scalar loop and once for the
    # lanes of the vector kernel
    need = _closure(m, [m.dots[x].expr for x in states], percell)
    rl_syms = [e for x in states if sch[x].kind == "rl" for e in (sch[x].a, sch[x].b)]
    extra = {str(v) for e in rl_syms for v in e.free_symbols if str(v) in percell}
    need = _closure(m, [m.eqs[n].expr for n in extra], percell, start=set(need) | extra)
    used = _reads([m.eqs[n].expr for n in need] + [m.dots[x].expr for x in states], rl_syms) | set(states)
    has_rl = any(sch[x].kind == "rl" for x in states)
    inputs = [n for n in m.inputs if n in used]

    def body(ind, state_in, state_out, input_in, sel):
        for x in states:
            w(f"{ind}const double {names[x]} = {state_in(x)};")
        for n in inputs:
            w(f"{ind}const double {names[n]} = {input_in(n)};")
        for n in need:
            w(f"{ind}const double {names[n]} = {cexpr(m.eqs[n].expr, names, guards, sel)};")
        for x in states:
            rate = cexpr(m.dots[x].expr, names, guards, sel)
            if sch[x].kind == "rl":
                xinf, tau = c_of_sympy(-sch[x].a / sch[x].b, names), c_of_sympy(-1 / sch[x].b, names)
                w(f"{ind}/* {x}: Rush-Larsen, {x}_inf + ({x} - {x}_inf) exp(-dt / tau); scheme fe: forward Euler */")
                w(f"{ind}const double {x}_inf_ = {xinf};")
                w(f"{ind}const double {x}_tau_ = {tau};")
                rl = f"{x}_inf_ + ({names[x]} - {x}_inf_) * exp(-dt / {x}_tau_)"
                fe = f"{names[x]} + dt * ({rate})"
                if sel:
                    w(f"{ind}{state_out(x)} = cdm_sel(fe, {fe}, {rl});")
                else:
                    w(f"{ind}{state_out(x)} = fe ? {fe} : {rl};")
            else:
                w(f"{ind}{state_out(x)} = {names[x]} + dt * ({rate}); /* forward Euler */")

    w("/* One step of LANES cells held in y (states) and x (inputs), lane by lane: every cell goes through these")
    w(" * lanes (padded at the end of a range), so that its result does not depend on how the cells are split")
    w(" * among threads. Compiled for AVX-512, AVX2 and the baseline (target_clones), with glibc's vector math")
    w(" * (libmvec, within 4 ulp of the scalar functions). */")
    w("#define LANES 8")
    w("#define N_IN " + str(max(1, len(inputs))))
    w("CDM_CLONES")
    w("static void model_lanes(const model_inst *in, double y[N_STATES][LANES], const double x[N_IN][LANES])")
    w("{")
    w("    const double dt = in->dt_ms;")
    if has_rl:
        w("    const int fe = in->scheme == 1;")
    w("    (void)x;")
    _locals_params(m, w, names, "in->p", used)
    _locals_fixed(w, names, fixed, used)
    w("    CDM_SIMD_LOOP")
    w("    for (int l = 0; l < LANES; l++) {")
    body("        ", lambda x: f"y[S_{x}][l]", lambda x: f"y[S_{x}][l]",
         lambda n: f"x[{inputs.index(n)}][l]", True)
    w("    }")
    w("}")
    w("")
    w("static void model_range_simd(model_inst *in, size_t begin, size_t end)")
    w("{")
    w("    double y[N_STATES][LANES], x[N_IN][LANES];")
    w("    memset(x, 0, sizeof x);")
    w("    for (size_t i0 = begin; i0 < end; i0 += LANES) {")
    w("        const size_t n = end - i0 < LANES ? end - i0 : LANES;")
    w("        for (int l = 0; l < LANES; l++) {")
    w("            const size_t i = i0 + ((size_t)l < n ? (size_t)l : 0); /* padding: a copy of the first cell */")
    if inputs:
        w("            const size_t c = in->cells[i];")
    w("            for (int s = 0; s < N_STATES; s++)")
    w("                y[s][l] = in->y[s][i];")
    for k, n in enumerate(inputs):
        src = f"in->in_{n} ? in->in_{n}[c] : 0.0" if m.inputs[n].optional else f"in->in_{n}[c]"
        w(f"            x[{k}][l] = {src};")
    w("        }")
    w("        model_lanes(in, y, x);")
    w("        for (size_t l = 0; l < n; l++)")
    w("            for (int s = 0; s < N_STATES; s++)")
    w("                in->y[s][i0 + l] = y[s][l];")
    w("    }")
    w("}")
    w("")
    w("static void model_range(void *arg, size_t begin, size_t end)")
    w("{")
    w("    model_inst *in = arg;")
    w("    if (in->simd) {")
    w("        model_range_simd(in, begin, end);")
    w("    } else {")
    w("        const double dt = in->dt_ms;")
    if has_rl:
        w("        const int fe = in->scheme == 1;")
    _locals_params(m, w, names, "in->p", used, indent="        ")
    _locals_fixed(w, names, fixed, used, indent="        ")
    for x in states:
        w(f"        double *const y_{x} = in->y[S_{x}];")
    w("        for (size_t i = begin; i < end; i++) {")
    if inputs:
        w("            const size_t c = in->cells[i];")

    def scalar_input(n):
        return f"in->in_{n} ? in->in_{n}[c] : 0.0" if m.inputs[n].optional else f"in->in_{n}[c]"
    body("            ", lambda x: f"y_{x}[i]", lambda x: f"y_{x}[i]", scalar_input, False)
    w("        }")
    w("    }")
    w("    for (size_t i = begin; i < end; i++)")
    w("        model_outputs(in, i);")
    w("}")
    w("")
    w("static int model_step(void *inst, double t_ms, double dt_ms)")
    w("{")
    w("    model_inst *in = inst;")
    w("    (void)t_ms;")
    w("    if (!(dt_ms > 0.0))")
    w("        return in->host->error(in->hctx, CARDEM_EUNSTABLE, \"step dt_ms = %g must be positive\", dt_ms);")
    if vn:
        w("    if (dt_ms > in->dt_max_ms)")
        w("        return in->host->error(in->hctx, CARDEM_EUNSTABLE, \"step dt_ms = %g exceeds the forward-Euler \"")
        w("                               \"bound %.4g ms\", dt_ms, in->dt_max_ms);")
    w("    in->dt_ms = dt_ms;")
    w("    return in->host->parallel_for(in->hctx, in->n, model_range, in);")
    w("}")
    w("")
    w("static size_t model_states(void *inst, cardem_state_array *out)")
    w("{")
    w("    model_inst *in = inst;")
    w("    if (out)")
    w("        for (int s = 0; s < N_STATES; s++)")
    w("            out[s] = (cardem_state_array){state_names[s], state_units[s], in->y[s], in->n, 1};")
    w("    return N_STATES;")
    w("}")
    w("")
    w("static int model_state_range(void *inst, size_t a, double *min_value, double *max_value)")
    w("{")
    w("    (void)inst;")
    w("    if (a >= N_STATES || !state_bounded[a])")
    w("        return 0;")
    w("    *min_value = state_min[a];")
    w("    *max_value = state_max[a];")
    w("    return 1;")
    w("}")
    w("")
    w("static int model_restored(void *inst)")
    w("{")
    w("    model_inst *in = inst;")
    w("    for (size_t i = 0; i < in->n; i++)")
    w("        model_outputs(in, i);")
    w("    return CARDEM_OK;")
    w("}")
    w("")
    w("static const cardem_module_desc model_desc = {")
    w("    .abi_major = CARDEM_ABI_MAJOR,")
    w("    .abi_minor = CARDEM_ABI_MINOR,")
    w(f"    .name = {cstr(name)},")
    w(f"    .version = {cstr(m.version)},")
    w("    .stage = CARDEM_STAGE_IONIC,")
    w(f"    .summary = {cstr(m.summary)},")
    w(f"    .reference = {cstr(m.reference)},")
    w("    .params = params,")
    w("    .n_params = P_COUNT,")
    w("    .fields = fields,")
    w("    .n_fields = CARDEM_COUNT(fields),")
    w("    .ops = {.create = model_create, .init = model_init, .step = model_step, .states = model_states,")
    w("            .restored = model_restored, .destroy = model_destroy},")
    w("    .state_range = model_state_range,")
    w("};")
    w("")
    w("CARDEM_MODULE_DEFINE(model_desc)")
    report = {"module": name, "model": m.name, "source": rel, "sha1": digest,
              "schemes": {x: {"scheme": sch[x].kind, "why": sch[x].why} for x in states},
              "fixed_equations": fixed, "per_cell_equations": need,
              "singular_points": [{"equation": p.eq, "line": p.line, "V0_mV": p.v0, "removable": p.removable,
                                   "limit": p.coeffs[0] if p.removable else None,
                                   "window_mV": p.window, "max_rel_error": getattr(p, "max_rel_error", None)}
                                  for p in points], "singular_notes": sing_notes}
    return "\n".join(L) + "\n", report


def _all_names(m):
    s = set()
    for st in list(m.eqs.values()) + list(m.dots.values()) + m.outputs:
        s.update(st.expr.names())
    return s


def _reads_input_or_t(m, n, memo=None):
    memo = {} if memo is None else memo
    if n in memo:
        return memo[n]
    r = False
    for x in m.eqs[n].expr.names():
        if x in m.inputs or x == "t" or (x in m.eqs and _reads_input_or_t(m, x, memo)):
            r = True
            break
    memo[n] = r
    return r


def _closure(m, exprs, percell, start=None):
    """The per-cell equations the expressions need, in the checker's order."""
    want = set(start or ())
    stack = [n for e in exprs for n in e.names()]
    while stack:
        n = stack.pop()
        if n in m.eqs and n in percell and n not in want:
            want.add(n)
            stack.extend(m.eqs[n].expr.names())
        elif n in m.eqs and n in percell:
            continue
    return [n for n in m.order if n in want]


def _unit_text(m, n):
    st = m.eqs[n]
    return st.unit or show(m.units[n]).split(" (")[0]


def _reads(exprs, syms=()):
    """Every name the expressions (nodes) and sympy expressions read."""
    out = set()
    for e in exprs:
        out.update(e.names())
    for e in syms:
        out.update(str(x) for x in e.free_symbols)
    return out


def _locals_params(m, w, names, arr, used, indent="    "):
    for p in m.params:
        if p in used:
            w(f"{indent}const double {names[p]} = {arr}[P_{p}];")
    for c, st in m.consts.items():
        if c in used:
            w(f"{indent}const double {names[c]} = {cnum(st.value)}; /* [{st.unit}] */")


def _locals_fixed(w, names, fixed, used, indent="    "):
    for n in fixed:
        if n in used:
            w(f"{indent}const double {names[n]} = in->{names[n]};")


def _locals_states(m, w, names, states, arr, idx, used, indent="    ", src=None):
    for x in states:
        if x in used:
            s = src(x) if src else f"{arr}[S_{x}][{idx}]" if arr else f"y_{x}[{idx}]"
            w(f"{indent}const double {names[x]} = {s};")


def _locals_inputs(m, w, names, cell, used, indent="    "):
    for n, st in m.inputs.items():
        if n not in used:
            continue
        if st.optional:
            w(f"{indent}const double {names[n]} = in->in_{n} ? in->in_{n}[{cell}] : 0.0;")
        else:
            w(f"{indent}const double {names[n]} = in->in_{n}[{cell}];")
