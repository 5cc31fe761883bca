"""`dissect interlock`: one shape cut into interlocking pieces, by an exact SAT search or the
designer's construction tree.

search  the request, the choice of method and the result (`interlock`, `to_puzzle`)
exact   the SAT formulation (generalized or recursive interlocking)
tree    the designer's construction tree with the identity transform
shape   SHAPE arguments: meshes and cube:N / box:AxBxC primitives
run     `run_interlock`: shape -> files
"""
