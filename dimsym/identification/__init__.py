"""From measured torques to the identified robot, and the trajectories that excite it.

Takes a result (the base set) and a measured log, and gives estimated base parameters
(least squares, or physically consistent standard parameters with `--feasible`), their
validation on held-out data, the robot file written back with the identified inertials, and
excitation trajectories (`dimsym excite`). Uses the base regressor of `dimsym.numeric`.
"""
