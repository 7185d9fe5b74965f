"""Every design parameter has one physically meaningful range, declared beside it: a number
that means nothing (1e300, -1e300) is refused by every design, naming the parameter.
"""

import pytest

from sourceseek.designs import REGISTRY
from sourceseek.errors import ParameterError
from sourceseek.strict import numeric

CASES = [
    (name, field)
    for name, cls in REGISTRY.items()
    for field, info in cls.Params.model_fields.items()
    if numeric(info.annotation)
]


def _base(cls):
    kw = {"sample_time": 0.1}
    if "dither_frequency" in cls.Params.model_fields:
        kw["dither_frequency"] = 4.0
    return kw


@pytest.mark.parametrize(("design", "field"), CASES)
@pytest.mark.parametrize("value", [1e300, -1e300])
def test_a_number_that_means_nothing_is_refused(design, field, value):
    cls = REGISTRY[design]
    with pytest.raises(ParameterError) as err:
        cls(**{**_base(cls), field: value})
    assert field in str(err.value)


def test_every_design_has_its_sample_time_bounded_below():
    for cls in REGISTRY.values():
        with pytest.raises(ParameterError, match="sample_time"):
            cls(**{**_base(cls), "sample_time": 1e-9})
