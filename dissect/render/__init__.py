"""Pictures of voxel puzzles on the core alone: the palette, cameras and voxel drawing (`draw`) and
the solver's previews (`preview`).
"""
