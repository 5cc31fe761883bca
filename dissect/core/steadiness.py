"""What was measured about a puzzle's steadiness, in a few words (plain data).

`dissect sim` writes a long report (sim.json, docs/architecture.md "sim
output"). The manual's cover, the build's summary and report.json say only
what it measured: which checks ran, steady or not, the smallest load the
static check found held, at which fit pressure and friction; and that nothing
was measured when no report exists. Everything here reads the report as a
dict, so every stage can use it without importing the simulator.
"""

from __future__ import annotations

NOT_CHECKED = (
    "its steadiness was not checked (`dissect sim`, or `dissect build`, simulates it and "
    "checks its statics)"
)


def _count(tests, prefix: str) -> str | None:
    sel = [t for t in tests if str(t.get("test", "")).startswith(prefix)]
    return f"{sum(bool(t.get('pass')) for t in sel)}/{len(sel)}" if sel else None


def form_summary(form: dict, parameters: dict | None = None) -> dict:
    """The measured verdicts of one form of a sim report (plain data)."""
    parameters = parameters or {}
    tests = form.get("tests") or []
    out = {
        "form": form.get("name"),
        "steady": form.get("steady"),
        "fit_pressure_kpa": parameters.get("fit_pressure_kpa"),
        "friction": parameters.get("friction"),
        "dynamic": None,
        "static": None,
    }
    if form.get("dynamic_steady") is not None or (tests and "dynamic_steady" not in form):
        out["dynamic"] = {
            "steady": form.get("dynamic_steady", form.get("steady")),
            "shake": _count(tests, "shake"),
            "blanket": _count(tests, "drop-soft"),
            "hard_floor": _count(tests, "drop-hard"),
        }
    st = form.get("static")
    if st:
        hand = st.get("hand_g") or {}
        worst = min(hand.items(), key=lambda kv: kv[1]) if hand else None
        out["static"] = {
            "steady": st.get("steady"),
            "loads": _count(st.get("tests") or [], ""),
            "weakest_hand_g": worst[1] if worst else None,
            "weakest_hand_direction": worst[0] if worst else None,
        }
    failures = form.get("failures") or []
    out["first_failure"] = failures[0] if failures else None
    return out


def summary(report: dict | None) -> dict:
    """report.json's `steadiness`: per form, what the checks found (or that none ran)."""
    if not report:
        return {"checked": False, "note": NOT_CHECKED, "forms": []}
    params = report.get("parameters") or {}
    return {
        "checked": True,
        "checks": report.get("checks", ["dynamic"]),
        "steady": report.get("steady"),
        "forms": [form_summary(f, params) for f in report.get("forms") or []],
    }


def sentence(fs: dict) -> str:
    """One sentence of what was measured about a form (form_summary's dict)."""
    dyn, st = fs.get("dynamic"), fs.get("static")
    if dyn is None and st is None:
        return f"{fs['form']}: {NOT_CHECKED}."
    parts = []
    if dyn:
        bits = [
            f"{dyn[k]} {name}"
            for k, name in (("shake", "shakes"), ("blanket", "blanket drops"))
            if dyn.get(k)
        ]
        parts.append("simulated: " + ", ".join(bits) if bits else "simulated")
    if st:
        s = f"static check: {st['loads']} loads held"
        if st.get("weakest_hand_g") is not None:
            s += f", at least {st['weakest_hand_g']:.1f} g in the hand"
        parts.append(s)
    fit = ""
    if fs.get("fit_pressure_kpa") is not None:
        fit = f" at a snug fit of {fs['fit_pressure_kpa']:g} kPa, friction {fs.get('friction')}"
    which = " and ".join(
        n for n, v in (("the simulation", dyn), ("the static check", st)) if v is not None
    )
    if fs.get("steady"):
        return f"{fs['form']} holds together by its shape and a snug fit in {which} ({'; '.join(parts)}){fit}."
    why = f": {fs['first_failure']}" if fs.get("first_failure") else ""
    return f"{fs['form']} is NOT steady in {which} ({'; '.join(parts)}){fit}{why}."
