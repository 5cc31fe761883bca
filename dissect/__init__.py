"""dissect: design steady 3D dissection puzzles and take them to the printer.

The one import namespace of the project, in one-way layers (docs/architecture.md):
`dissect.core` (shared model and helpers) <- `dissect.render` (pictures) <- the
stages `dissect.solver`, `dissect.fab`, `dissect.sim`, `dissect.manual` <-
`dissect.pipeline` (`build`) <- `dissect.cli` (the `dissect` command).
"""

__version__ = "0.1.0"
