"""The solver stage: meshes -> voxels -> an interlocking dissection -> puzzle.json.

  voxelize   paper section 3: meshes -> solid voxel models of equal volume
  planar_input  2D inputs (SVG, PNG/JPEG, square:/rect:/disk:) -> one-voxel-thick grids
  design/    the two-shape designer of the paper, one module per section
  interlock/ one shape cut into interlocking pieces (`dissect interlock`)
  sat        the SAT toolkit both exact searches share (clauses, neighbours, solver calls)
  outputs    writing a run's puzzle.json, report.json and pictures

The puzzle model, grids, blocking graphs and the checker are in `dissect.core`;
pictures in `dissect.render`.
"""
