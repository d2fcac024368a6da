"""Fixtures shared by the benchmark tests."""
from __future__ import annotations

import json

import pytest

from gopi_geo.bench.boxroom import example_case
from gopi_geo.io import save_case


@pytest.fixture(scope="session")
def make_bench(tmp_path_factory):
    """``make_bench(name, n)``: a benchmark folder whose test split is n copies of the 160x120 example case
    (test/case_0 ...), with its manifest."""

    def make(name: str, n: int):
        root = tmp_path_factory.mktemp(name)
        case, ref = example_case(160, 120)
        for i in range(n):
            save_case(case, root / "test" / f"case_{i}", ref)
        (root / "manifest.json").write_text(json.dumps({"splits": {"test": [f"test/case_{i}" for i in range(n)]}}))
        return root

    return make
