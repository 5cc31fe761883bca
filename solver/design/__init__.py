"""The two-shape designer: the planned design (default) and the paper's construction (sections 4-5).

  plan         (ours) common chunks of both shapes, a seed pair per piece
  planned      (ours) the whole puzzle as one SAT formula, then improvement steps
  steadiness   (ours) the static check of both forms, what the improvement steps climb
  params       the parameters of each step (frozen dataclasses; `Params.default()` is `dissect design`)
  metrics      5.1 compatibility, compactness, accessibility, noticeability
  coseeding    5.2 seed pairs, extraction directions, piece transform
  coexpanding  5.2 growing a piece in both models at once
  cocleaning   5.2 absorbing fragments left in the remaining volume
  formal_model 4.3 the three requirements of generalized interlocking
  stabilize    5.3 co-blocking structures for missing blocking directions
  search       5.4 construction tree with backtracking
  endgame      5.4 (our extension) the last pieces as one SAT formula
  postprocess  5.5 adding deleted boundary voxels back
and the plumbing: state (the construction state and the types every designer shares:
`make_inputs`, `Stats`, `TimeLimit`, `NoSolution`), alignments (FFT overlap
of two volumes), designer (`design_models`: voxel models -> puzzle), run
(`run_design`, the package's `design`: meshes -> files), portfolio (seeds in parallel, in processes
or on Ray: `PortfolioParams`, `design_portfolio`).
"""

from dissect.core.lazy import entry_points

# The entry point: `design(mesh_a, mesh_b, params, resolution=, up_a=, up_b=, voxel_size_mm=,
# out_dir=, ...) -> DesignResult` (run.run_design: meshes -> puzzle.json, report.json, pictures).
__all__ = ["design", "Params", "ShapeParams", "PortfolioParams"]
__getattr__, __dir__ = entry_points(
    __name__,
    {
        "design": ".run:run_design",
        "Params": ".params:Params",
        "ShapeParams": ".params:ShapeParams",
        "PortfolioParams": ".portfolio:PortfolioParams",
    },
)
