"""The values the analysis options take, in one light module.

The command line offers them before sympy, pinocchio or numba is imported, `AnalysisOptions`
validates against them, and the stages read them: one list of each, here.
"""

ENGINES = ("indexed", "enumerate")  # the symbolic search engines (dimsym.symbolic.search)
METHODS = ("iriarte", "mlc1994")  # how the base parameters are found
OBSERVATIONS = ("dynamic", "hg")  # what W observes: inverse dynamics, or the energy blocks H and g
PARTS = ("full", "inertia", "gravity")  # which block of the `hg` observation


def resolve_observation(observation: str | None, part: str = "full") -> str:
    """The observation a part needs: `dynamic` by default, `hg` (required) for a part.

    Raises ValueError for an unknown observation or part, or a part with `dynamic`.
    """
    if part not in PARTS:
        raise ValueError(f"part must be one of {', '.join(PARTS)}, got {part!r}")
    if observation is None:
        return "dynamic" if part == "full" else "hg"
    if observation not in OBSERVATIONS:
        raise ValueError(f"observation must be one of {', '.join(OBSERVATIONS)}, got {observation!r}")
    if part != "full" and observation != "hg":
        raise ValueError(f"part {part!r} is a block of the 'hg' observation, not of {observation!r}")
    return observation
