"""The test tiers (tests/conftest.py, TIERS): ``python -m pytest`` runs the tests without a tier
mark, ``-m`` picks tiers, a test named by its node id runs whatever its marks; ``.ci/run`` runs
the default tier, every marked tier, and the default tier in a random order."""

from __future__ import annotations

import pytest

from .conftest import MARKED_TIERS, ROOT, TIERS

pytest_plugins = ["pytester"]

TIERED = '''
import pytest

def test_plain():
    pass

@pytest.mark.slow
def test_slow():
    pass

@pytest.mark.cli
@pytest.mark.survival
def test_killed():
    pass

@pytest.mark.parametrize("task", [1, pytest.param(2, marks=pytest.mark.grid)])
def test_grid(task):
    pass
'''


@pytest.fixture
def suite(pytester):
    pytester.makeconftest((ROOT / "tests" / "conftest.py").read_text())
    pytester.makepyfile(test_tiered=TIERED)
    return pytester


def test_the_default_tier_is_the_unmarked_tests_and_the_marked_tiers_are_the_rest(suite):
    suite.runpytest("-p", "no:randomly").assert_outcomes(passed=2, deselected=3)  # plain, grid[1]
    suite.runpytest("-p", "no:randomly", "-m", MARKED_TIERS).assert_outcomes(passed=3, deselected=2)
    suite.runpytest("-p", "no:randomly", "-m", "cli").assert_outcomes(passed=1, deselected=4)


def test_each_pass_ends_with_each_tiers_count_and_time(suite):
    result = suite.runpytest("-p", "no:randomly", "-m", MARKED_TIERS)
    result.stdout.fnmatch_lines(["tiers: cli 1 tests * min; grid 1 tests * min; slow 1 tests * min; "
                                 "survival 1 tests * min"])
    suite.runpytest("-p", "no:randomly").stdout.fnmatch_lines(["tiers: default 2 tests * min"])


def test_a_test_named_by_its_node_id_runs_whatever_its_tier(suite):
    suite.runpytest("-p", "no:randomly", "test_tiered.py::test_slow").assert_outcomes(passed=1)
    suite.runpytest("-p", "no:randomly", "test_tiered.py::test_grid").assert_outcomes(passed=2)


def test_a_misspelt_tier_mark_is_an_error(suite):
    suite.makepyfile(test_typo="import pytest\n\n@pytest.mark.slwo\ndef test_typo():\n    pass\n")
    suite.runpytest("-p", "no:randomly", "--strict-markers", "test_typo.py").assert_outcomes(errors=1)


def test_ci_runs_the_default_tier_every_marked_tier_and_the_default_tier_in_a_random_order():
    script = (ROOT / ".ci" / "run").read_text()
    passes = [line.strip() for line in script.splitlines() if line.strip().startswith("python -m pytest")]
    assert passes == ["python -m pytest -n 2 --durations=15",
                      f'python -m pytest -n 2 -m "{MARKED_TIERS}" --durations=15',
                      "python -m pytest -n 2 -p randomly --durations=15"]
    readme = (ROOT / "README.md").read_text()
    tests = readme[readme.index("## Tests"):].split("\n## ")[0]
    assert f'python -m pytest -n 2 -m "{MARKED_TIERS}"' in tests and all(f"`{tier}`" in tests for tier in TIERS)
