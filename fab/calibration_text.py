"""calibration.md: how to print the fit calibration, measure it and use the result.

Made from the calibration document (what fab.calibration writes as
calibration.json), so the numbers in the text are the print's own.
Units: mm, mm^2, N, g, kPa.
"""

from __future__ import annotations

from dissect.core import fitcal


def _g(x: float) -> str:
    return f"{x:g}"


def instructions(doc: dict) -> str:
    """The human instructions for the calibration print described by `doc`."""
    peg, pegs = doc["peg"], doc["pegs"]
    mu, area = doc["friction"], peg["clamped_area_mm2"]
    p_ref = doc["reference_fit_pressure_kpa"]
    push_ref = fitcal.push_from_fit_pressure(p_ref, area, mu)
    grams_ref = push_ref / fitcal.G_N_PER_GRAM
    per_newton = fitcal.fit_pressure_from_push(1.0, area, mu)  # kPa per N of push
    sx, sy = peg["section_mm"]
    hx, hy, hz = doc["holder"]["size_mm"]
    cx, cy, cz = doc["holder"]["chamber_mm"]
    cs = ", ".join(_g(p["clearance_mm"]) for p in pegs)
    sliced = doc["plates"][0]["gcode"]
    lines = [
        f"# Fit calibration for {doc['printer_name']}",
        "",
        f"Pegs in slots at the clearances {cs} mm, around {_g(doc['clearance_mm'])} mm, to "
        "measure how tightly this printer's pieces fit: the fit pressure that "
        f"`dissect sim` models (`--fit-pressure`, default {_g(p_ref)} kPa). Pushing a piece out "
        "of the faces it is clamped between takes friction x pressure x clamped area; here you "
        "measure that push on a peg whose clamped area is known and work the pressure out.",
        "",
        "## Print",
        "",
        f"- `{doc['plates'][0]['file']}`"
        + (f" (sliced: `{sliced}`, {doc['plates'][0]['print_time']})" if sliced else "")
        + f": one plate. For each clearance a holder ({_g(hx)} x {_g(hy)} x {_g(hz)} mm, printed "
        f"upside down on the mouth of its slot) and a peg ({_g(sx)} x {_g(sy)} x "
        f"{_g(peg['length_mm'])} mm, standing on an end). `pieces/` has each part as an STL.",
        "- Print it with the material and settings you print puzzles with: the fit depends on "
        "them as much as on the clearance.",
        "- Each part is engraved with its clearance in hundredths of a millimetre (`15` = 0.15 mm): "
        "the holder on one side, the peg on its top end. Keep each peg with the holder of its "
        "number.",
        "",
        "| engraved | clearance | holder | peg |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {p['label']} | {_g(p['clearance_mm'])} mm | `{p['holder']}` | `{p['peg']}` |"
        for p in pegs
    ]
    lines += [
        "",
        "## Measure",
        "",
        "You need a kitchen scale that reads grams and a pencil.",
        "",
        "1. Trim any first-layer lip (elephant's foot) off the pegs' ends and the slots' mouths "
        "with a knife: it is no part of the fit of the faces.",
        f"2. Stand a holder on the scale with its wide chamber ({_g(cx)} x {_g(cy)} mm, "
        f"{_g(cz)} mm high) down and its engraved number upright: the {_g(sx)} mm square slot, "
        f"{_g(peg['slot_length_mm'])} mm long, opens at the top. Tare the scale.",
        "3. Put the peg of the same number into the slot, engraved end up, and press it down "
        "with a thumb, slowly and steadily, until its top is level with the holder's top. Press "
        "on the peg only. From "
        f"{_g(peg['slot_length_mm'])} mm of travel on, the whole slot grips it. Read the largest "
        "weight the scale shows, in grams.",
        "4. Lift the holder off the scale and push the peg on through with the pencil; it "
        "drops out of the chamber's open bottom.",
        "5. Do it three times per peg and keep the middle reading (the first push on a fresh "
        "print is often the highest).",
        "",
        "## Compute",
        "",
        "    push (N)           = grams x 0.00981",
        "    fit pressure (kPa) = 1000 x push (N) / (friction x clamped area (mm^2))",
        f"                       = 1000 x push / ({_g(mu)} x {_g(area)})"
        f" = push (N) x {_g(round(per_newton, 6))}",
        "",
        f"The clamped area is the four walls of the slot along its length: 4 x {_g(sx)} mm x "
        f"{_g(peg['slot_length_mm'])} mm = {_g(area)} mm^2, the area `dissect sim` counts for "
        "such a peg (the faces before the clearance moves them in; the printed faces are a few "
        "per cent smaller, `contact_area_mm2` in calibration.json, and the sim ignores that "
        f"too). The friction {_g(mu)} is the sim's default; if you run the sim with "
        "`--friction MU`, divide by that MU instead, so that the sim's fit gives back the push you "
        f"measured. At {_g(p_ref)} kPa the push is {push_ref:.1f} N, {grams_ref:.0f} g on the "
        "scale.",
        "",
        "| engraved | clearance | your reading (g) | push (N) | fit pressure (kPa) |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {p['label']} | {_g(p['clearance_mm'])} mm | | | |" for p in pegs]
    lines += [
        "",
        "In Python: `dissect.core.fitcal.fit_pressure_from_push(push_n, "
        f"{_g(area)})` or `fitcal.fit_pressure_from_peg_push(push_n)`.",
        "",
        "## Use the number",
        "",
        "Take the reading of the peg at the clearance you print the puzzle with (`dissect fab "
        "--clearance`, or the printer profile's `default_clearance_mm`).",
        "",
        "- Simulate with it: `dissect sim PUZZLE.json --fit-pressure KPA`, or give the push "
        "itself: `dissect sim PUZZLE.json --fit-from-push NEWTONS`.",
        f"- Keep it in the printer profile (`printers/{doc['printer']}.toml`, or your own copy "
        "of it passed to `--printer`): `fit_pressure_kpa = KPA`, measured at the profile's "
        "`default_clearance_mm`. `dissect fab` reads and checks it, and `dissect build` runs "
        "the sim at it.",
        f"- A peg that takes much less than {grams_ref:.0f} g fits more loosely than the sim's "
        "default assumes, and the sim's verdict is then optimistic: simulate with your number, "
        "or print with the clearance whose peg is tighter.",
        "",
        "The model takes the pressure as the same on every clamped face, whatever its size. "
        "The calibration's clamped faces are printed as vertical walls; the faces of a puzzle's "
        "pieces that lie on the bed or face up in print fit somewhat differently.",
        "",
    ]
    return "\n".join(lines)
