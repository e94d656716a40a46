"""Every script in examples/ is run by a test (the study tests run them and check their output)."""

from pathlib import Path

ROOT = Path(__file__).parent.parent


def test_every_example_is_run_by_a_test():
    tests = "".join(p.read_text() for p in (ROOT / "tests").glob("test_*.py"))
    scripts = sorted(p.name for p in (ROOT / "examples").glob("*.py"))
    assert scripts
    missing = [name for name in scripts if f'"{name}"' not in tests]
    assert not missing, f"examples without a test that runs them: {missing}"
