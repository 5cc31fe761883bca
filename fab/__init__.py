"""The fab stage: puzzle.json + a printer profile -> printable solids, plates, 3MF/STL and G-code.

`dissect.fab.pipeline.run_fab` is the entry point; docs/fab.md describes the
rules (clearance, labels, orientation, plates, slicer).
`dissect.fab.calibration.run_calibration` makes the fit calibration print
(docs/fab.md, "Calibrating the fit").
"""
