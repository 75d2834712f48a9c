"""Every URDF of example-robot-data through dimsym (marked robots: run with --robots after
pip install -e '.[robots]'): each gives a result whose expressions pass the row-space
check, with whatever stays numeric listed, or one clear error line."""
from pathlib import Path

import pytest

from dimsym.errors import InputError, MechanismError


def collection() -> list[Path]:
    """The URDF files the installed example-robot-data distribution ships (none if absent)."""
    from importlib import metadata
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return []
    return sorted(Path(dist.locate_file(f)) for f in dist.files or [] if str(f).endswith(".urdf"))


ROBOTS = collection()


@pytest.mark.robots
@pytest.mark.skipif(not ROBOTS, reason="example-robot-data is not installed (pip install -e '.[robots]')")
@pytest.mark.parametrize("path", ROBOTS, ids=[p.stem for p in ROBOTS])
def test_every_robot_of_the_collection(path):
    from dimsym.mechanism import load
    from dimsym.pipeline import analyze
    from dimsym.verify import check_result
    try:
        mech = load(path)
        result = analyze(mech, redraws=2)
    except (InputError, MechanismError) as exc:  # a clear error is an answer too: one line
        assert "\n" not in str(exc) and str(exc)
        return
    data = result.to_dict() if hasattr(result, "to_dict") else result.to_json()
    assert result.n_base > 0 and len(data["unresolved"]) == result.status_counts()["numeric"]
    assert check_result(mech, data, str(path), redraws=1).ok
