"""The 1994 results: the closed-form base set of a serial chain and the equivalence of two sets.

`mlc1994` gives the base parameters of a serial manipulator by Theorem 5 and Khalil's
regrouping rules (`--method mlc1994`); `equiv` decides whether two sets of base parameters are
the same set in disguise (Corollary 6, `dimsym equiv`). Imports the layers below the pipeline.
"""
