"""cardem-modelgen: cell models in cardem's model format (docs/model-format.md).

    python3 -m cardem.modelgen check MODEL.cdm [--json]                 # parse, check units and structure, report
    python3 -m cardem.modelgen generate MODEL.cdm -o MODULE.c [--name N] # the ionic module's C source
    python3 -m cardem.modelgen import-cellml MODEL.cellml -o MODEL.cdm     # CellML 1.0/1.1 into the format

check prints what the generator will make of the model: its states with their
initial values and schemes (Rush-Larsen for each state whose rate is linear
in itself, forward Euler for the rest), parameters, inputs and outputs, the
unit of every equation, and warnings (unused names). A model error is one
line naming FILE:LINE, exit status 2.
"""
import json
import os

from ..cli import Parser, cli, json_clean
from . import analysis, codegen, model


def report(m):
    """(text lines, dict) describing a checked model."""
    sch = analysis.schemes(m)
    init = analysis.initial_values(m, sch)
    d = {"model": m.name, "version": m.version, "summary": m.summary, "reference": m.reference, "file": m.path,
         "states": [], "params": [], "consts": [], "inputs": [], "outputs": [], "equations": [],
         "warnings": list(m.warnings)}
    for x, st in m.states.items():
        d["states"].append({"name": x, "unit": st.unit, "initial": init[x], "steady": st.value == "steady",
                            "range": list(st.range) if st.range else None, "scheme": sch[x].kind,
                            "why": sch[x].why, "membrane": bool(m.membrane and m.membrane.name == x)})
    for n, p in m.params.items():
        d["params"].append({"name": n, "value": p.value, "unit": p.unit,
                            "range": list(p.range) if p.range else None, "doc": p.doc})
    for n, c in m.consts.items():
        d["consts"].append({"name": n, "value": c.value, "unit": c.unit, "doc": c.doc})
    for n, i in m.inputs.items():
        d["inputs"].append({"name": n, "unit": i.unit, "optional": i.optional})
    outs = ([{"name": "Vm", "unit": "mV", "from": f"membrane {m.membrane.name}"}] if m.membrane else [])
    outs += [{"name": o.name, "unit": o.unit} for o in m.outputs]
    d["outputs"] = outs
    for n in m.order:
        d["equations"].append({"name": n, "unit": model.show(m.units[n]), "line": m.eqs[n].line})
    rl = [s["name"] for s in d["states"] if s["scheme"] == "rl"]
    fe = [s for s in d["states"] if s["scheme"] == "fe"]
    lines = [f"{m.name} {m.version}: {m.summary}", f"  file {m.path}", f"  reference: {m.reference}",
             f"  {len(m.states)} states, {len(m.params)} parameters, {len(m.consts)} constants, "
             f"{len(m.eqs)} equations; units checked in every equation",
             "  inputs: " + (", ".join(f"{i['name']} [{i['unit']}]" + (" (optional)" if i["optional"] else "")
                                       for i in d["inputs"]) or "none"),
             "  outputs: " + (", ".join(f"{o['name']} [{o['unit']}]" for o in outs) or "none"),
             f"  Rush-Larsen ({len(rl)}): " + (", ".join(rl) or "none"),
             f"  forward Euler ({len(fe)}): " + (", ".join(f"{s['name']} ({s['why']})" for s in fe) or "none"),
             "  states:"]
    w = max(len(s["name"]) for s in d["states"])
    for s in d["states"]:
        lines.append(f"    {s['name']:<{w}}  {s['initial']:<14.8g} [{s['unit']}]"
                     + ("  steady" if s["steady"] else "") + ("  membrane" if s["membrane"] else "")
                     + (f"  in [{s['range'][0]:g}, {s['range'][1]:g}]" if s["range"] else ""))
    for wmsg in m.warnings:
        lines.append(f"  warning: {wmsg}")
    return lines, d


def main(argv):
    ap = Parser(prog="cardem-modelgen", description=__doc__.split("\n\n")[0], epilog=__doc__,
                formatter_class=Parser.raw)
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=Parser)
    c = sub.add_parser("check", help="parse and check a model, report what the generator makes of it")
    c.add_argument("model", help="the model file (.cdm)")
    c.add_argument("--json", action="store_true", help="the report as JSON")
    g = sub.add_parser("generate", help="write the C source of the model's ionic module")
    g.add_argument("model", help="the model file (.cdm)")
    g.add_argument("-o", "--output", required=True, help="the C file to write")
    g.add_argument("--name", help="the module's name (default: the model's)")
    g.add_argument("--source-path", help="the model's path as the generated header names it (default: as given)")
    i = sub.add_parser("import-cellml", help="translate a CellML 1.0/1.1 model into the format, then check it")
    i.add_argument("cellml", help="the CellML file")
    i.add_argument("-o", "--output", required=True, help="the .cdm file to write")
    i.add_argument("--name", help="the model's name (default: the CellML model's)")
    i.add_argument("--membrane", help="COMPONENT.VARIABLE of the membrane potential (default: oxmeta annotation)")
    i.add_argument("--stimulus", help="COMPONENT.VARIABLE of the stimulus current (default: oxmeta annotation)")
    i.add_argument("--specific-capacitance", help="COMPONENT.VARIABLE of the capacitance per area, for a "
                   "stimulus per area (default: oxmeta membrane_capacitance)")
    i.add_argument("--capacitance-pF", type=float, help="the cell's capacitance Cm_pF (default 100 pF)")
    i.add_argument("--unit", action="append", default=[], metavar="COMPONENT.VARIABLE=UNIT",
                   help="take this variable's unit as UNIT (the format's unit text): for a file whose units are "
                        "wrong (repeatable; each is reported)")
    i.add_argument("--free-numbers", action="store_true",
                   help="ignore the units of the file's numbers (each number free): for files whose numbers' "
                        "units are wrong; the variables' units are still checked")
    a = ap.parse_args(argv)
    if a.cmd == "import-cellml":
        from . import cellml
        text, notes = cellml.to_cdm(a.cellml, a.membrane, a.stimulus, a.specific_capacitance, a.capacitance_pF,
                                    a.name, a.unit, a.free_numbers)
        tmp = a.output + ".tmp"
        with open(tmp, "w") as fh:
            fh.write(text)
        try:
            m = model.load(a.output, text)
            lines, _ = report(m)
            sign = cellml.stimulus_sign(m)
        except model.ModelError as e:
            raise model.ModelError(f"{e} (the translation of {a.cellml}, kept in {tmp})") from None
        if not sign > 0:
            raise model.ModelError(f"{a.cellml}: a depolarising I_stim lowers dV/dt ({sign:.3g} mV/ms per pA) in "
                                   f"the translation: the model's stimulus does not enter as an ionic current "
                                   f"does (kept in {tmp})")
        os.replace(tmp, a.output)
        print(f"{a.output}: from {a.cellml}")
        for n in notes:
            print(f"  {n}")
        print("\n".join(lines))
        return 0
    m = model.load(a.model)
    if a.cmd == "generate":
        text, rep = codegen.generate(m, a.name, a.source_path)
        tmp = a.output + ".tmp"
        try:
            with open(tmp, "w") as fh:
                fh.write(text)
            os.replace(tmp, a.output)
        except OSError as e:
            raise model.ModelError(f"{a.output}: cannot write: {e.strerror}") from None
        rl = [x for x, v in rep["schemes"].items() if v["scheme"] == "rl"]
        print(f"{a.output}: module {rep['module']} from {a.model}: {len(rep['schemes'])} states "
              f"(Rush-Larsen: {', '.join(rl) or 'none'}), {len(rep['per_cell_equations'])} equations per cell, "
              f"{len(rep['fixed_equations'])} fixed by the parameters")
        sp = rep["singular_points"]
        if sp:
            print(f"  singular points: {sum(p['removable'] for p in sp)} removable (0/0, replaced by their Taylor "
                  f"polynomial near the point), {sum(not p['removable'] for p in sp)} poles")
            for p in sp:
                print(f"    {p['equation']} (line {p['line']}) at V = {p['V0_mV']:.10g} mV: " +
                      (f"limit {p['limit']:.10g}, within {p['window_mV']:.3g} mV, largest relative error "
                       f"{p['max_rel_error']:.2g}" if p["removable"] else "pole, left as written"))
        for n in rep["singular_notes"]:
            print(f"    note: {n}")
        return 0
    lines, d = report(m)
    if a.json:
        print(json.dumps(json_clean(d), indent=1))
    else:
        print("\n".join(lines))
    return 0


if __name__ == "__main__":
    cli(main, "cardem-modelgen")
