import pytest

from tests.cases import CASES


def pytest_make_parametrize_id(config, val, argname):
    if argname == "case":
        return val.id
    return None


@pytest.fixture(params=CASES, ids=lambda c: c.id)
def case(request):
    return request.param
