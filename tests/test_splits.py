"""Which candidate splits the pipeline analyses: each phi2 once (two priority orders that give
the same dependent parameters give the same weights)."""
import dimsym
from dimsym import pipeline
from dimsym.base import compressed, greedy_split
from dimsym.observation import observe
from dimsym.verify import check_result

from conftest import CASES


def test_each_dependent_set_is_analysed_once(monkeypatch):
    """Without sums the PUMA 560's classical split leaves weights numeric, so the other orders
    are tried; of its four orders two give the same phi2 (greedy_split on W, here), and the
    symbolic stage runs once for each distinct one. The set chosen is still a correct base set."""
    mech = dimsym.load(CASES / "puma560.yaml")
    nb, _ = pipeline.numeric_stage(mech)
    W = compressed(observe(mech, None, None, 0))
    distinct = {frozenset(greedy_split(W, [k for k in order if k not in nb.no_effect])[1])
                for order in pipeline.candidate_orders(mech)}
    assert len(distinct) < len(pipeline.candidate_orders(mech))
    analysed = []
    stage = pipeline._symbolic_stage
    monkeypatch.setattr(pipeline, "_symbolic_stage",
                        lambda mech, split, *args: analysed.append(frozenset(split.dependent)) or
                        stage(mech, split, *args))
    result = dimsym.analyze(mech, sums=False)
    assert sorted(analysed, key=sorted) == sorted(distinct, key=sorted)
    assert result.settings["split"] != "classical"
    assert check_result(result.mechanism, result.to_dict()).ok
