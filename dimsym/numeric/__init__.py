"""Numbers: a `Mechanism` at a geometry -> pinocchio model, loop closure, W and its numeric base.

Takes a mechanism and gives the observation matrix W (tau = W phi) stacked over random states,
its rank, the split phi = (phi1, phi2) with the weights beta of phi_b = phi1 + beta phi2, the
length dimension of each weight, the named geometry and its random re-draws (and the diagnosis
of a special nominal geometry), the identifiability of the base, and the base regressor
W_b(q, qd, qdd) for identification. Imports `dimsym.io` and the top-level conventions only.
"""
