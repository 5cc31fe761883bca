"""`dissect printers`: list the printer profiles in printers/."""

NAME = "printers"
HELP = "list the printer profiles that `dissect fab --printer` accepts"
DESCRIPTION = (
    HELP + ": name, build volume (mm), nozzle (mm), layer height (mm), default "
    "clearance (mm), minimum wall (mm) and material. Profiles are the TOML files in "
    "printers/ (fields: docs/fab.md)."
)


def configure(p):
    p.add_argument("--json", action="store_true", help="print every profile's fields as JSON")


def run(args) -> int:
    from dataclasses import asdict

    from dissect.core import jsonfmt
    from dissect.fab.profiles import load_all

    printers = load_all()
    if args.json:
        print(jsonfmt.dumps([asdict(p) for p in printers]), end="")
        return 0
    rows = [
        (
            "NAME",
            "PRINTER",
            "TYPE",
            "BUILD VOLUME mm",
            "NOZZLE",
            "LAYER",
            "CLEARANCE",
            "MIN WALL",
            "MATERIAL",
        )
    ]
    for p in printers:
        x, y, z = p.build_volume_mm
        rows.append(
            (
                p.key,
                p.name,
                p.technology,
                f"{x:g} x {y:g} x {z:g}",
                f"{p.nozzle_mm:g}" if p.nozzle_mm else "-",
                f"{p.layer_height_mm:g}",
                f"{p.default_clearance_mm:g}",
                f"{p.min_wall_mm:g}",
                f"{p.material.name} {p.material.density_g_cm3:g} g/cm3",
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    return 0
