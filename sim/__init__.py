"""The sim stage: puzzle.json -> pybullet shake and drop tests -> a steadiness report
(`dissect.sim.runner.simulate`).
"""
