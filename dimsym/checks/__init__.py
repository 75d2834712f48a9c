"""Checks of a result given to dimsym: is it a correct set of base parameters?

`verify` re-draws the geometry and compares W's own base with the result's coefficients
(`dimsym check`); `physics` compares torques and ranks with the source file's own engine,
MuJoCo's `mj_inverse` or pinocchio's URDF reader (`dimsym check --physics`). Imports the
readers, the numeric stages and the geometry of the symbolic stage.
"""
