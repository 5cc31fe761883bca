"""`dissect interlock`: one shape cut into interlocking pieces, by an exact SAT search or the
designer's construction tree.

request  what is asked for: `Request` (pieces, equal, model, method, seed, time limit)
methods  the choice of method and the result (`interlock`, `to_puzzle`)
exact    the SAT formulation (generalized or recursive interlocking)
tree     the designer's construction tree with the identity transform
shape    SHAPE arguments: meshes and cube:N / box:AxBxC primitives
job      `run_interlock`: shape -> files, the entry point (also `dissect.solver.interlock.run_interlock`)
"""

from dissect.core.lazy import entry_points

__all__ = ["run_interlock", "Request"]
__getattr__, __dir__ = entry_points(
    __name__, {"run_interlock": ".job:run_interlock", "Request": ".request:Request"}
)
