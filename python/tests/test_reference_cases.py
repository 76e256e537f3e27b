"""The repository's reference cases (an independent implementation's outputs) through the
typed classes and through `slung.evaluate`, both to 1e-9 as the Rust tests require."""

from __future__ import annotations

from typing import Any, Dict

import pytest

import slung
from conftest import assert_close, reference_cases, typed_outputs

CASES = reference_cases()


def test_there_are_cases_of_every_reference_system() -> None:
    systems = {case["system"] for _, case, _ in CASES}
    assert systems == {"quad2d", "quad3d", "load"}
    assert len(CASES) >= 24


@pytest.mark.parametrize("where,case,expected", CASES, ids=[c[0] for c in CASES])
def test_typed_classes_match_the_reference(where: str, case: Dict[str, Any], expected: Dict[str, Any]) -> None:
    got = typed_outputs(case)
    for name, value in expected.items():
        assert name in got, f"{where}: the typed classes give no `{name}`"
        assert_close(f"{where} {name}", got[name], value)


@pytest.mark.parametrize("where,case,expected", CASES, ids=[c[0] for c in CASES])
def test_evaluate_matches_the_reference(where: str, case: Dict[str, Any], expected: Dict[str, Any]) -> None:
    answer = slung.evaluate(case)
    assert "error" not in answer, answer.get("error")
    assert answer["system"] == case["system"]  # the request is echoed
    for name, value in expected.items():
        assert_close(f"{where} {name}", answer["outputs"][name], value)
