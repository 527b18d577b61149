import pytest

from tests.cases import CASES
from tests.generators import LONG


def pytest_collection_modifyitems(config, items):
    """Tests marked `long` run only in the long runs (TGOLC_LONG_TESTS=N) or when `-m` selects by mark
    (`pytest -m long`); otherwise they are deselected, and pytest counts them as such."""
    if LONG or config.getoption("markexpr"):
        return
    kept = [item for item in items if item.get_closest_marker("long") is None]
    if len(kept) < len(items):
        config.hook.pytest_deselected(items=[item for item in items if item.get_closest_marker("long") is not None])
        items[:] = kept


def pytest_make_parametrize_id(config, val, argname):
    if argname == "case":
        return val.id
    return None


@pytest.fixture(params=CASES, ids=lambda c: c.id)
def case(request):
    return request.param
