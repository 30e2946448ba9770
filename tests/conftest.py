"""Shared fixtures: the whole computation runs once per test session."""

import pytest

from replication.augmentation import augmented_plants
from replication.ledger import build_ledger
from replication.parameters import default_parameters
from replication.pipeline import compute, jsonable


@pytest.fixture(scope="session")
def params():
    return default_parameters()


@pytest.fixture(scope="session")
def plants(params):
    return augmented_plants(params)


@pytest.fixture(scope="session")
def results(params):
    raw, _ = compute(params, progress=None)
    out = jsonable(raw)
    out["ledger"] = build_ledger(out)
    return out
