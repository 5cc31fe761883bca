"""The fab stage: puzzle.json + a printer profile -> printable solids, plates, 3MF/STL and G-code.

Entry points (docs/fab.md describes the rules: clearance, labels,
orientation, plates, slicer):

  fabricate(puzzle, printer_name, out_dir, ...) -> manifest   fab.printjob, `dissect fab`
  calibrate(printer_name, out_dir, ...) -> calibration       fab.calibration, the fit
                                                             calibration print ("Calibrating the fit")
  export(puzzle, out, ExportParams(...)) -> summary          fab.export, `dissect export`: a BurrTools
                                                             file (fab.burrtools), STEP or STL (fab.cad)

Imported on first use (dissect.core.lazy): the package itself stays light.
"""

from dissect.core.lazy import entry_points

__all__ = ["fabricate", "calibrate", "export"]
__getattr__, __dir__ = entry_points(
    __name__,
    {
        "fabricate": ".printjob:fabricate",
        "calibrate": ".calibration:calibrate",
        "export": ".export:export",
    },
)
