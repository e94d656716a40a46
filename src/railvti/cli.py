"""The ``railvti`` command line (click)."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import click

from .scenario import Scenario, ScenarioError, ScenarioWarning, load_scenario

EXIT_INVALID = 2


def _load(path: str) -> Scenario:
    """Load a scenario or exit 2 with the validation message (no traceback)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ScenarioWarning)
        try:
            scenario = load_scenario(path)
        except ScenarioError as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(EXIT_INVALID)
    for w in caught:
        click.echo(f"warning: {w.message}", err=True)
    return scenario


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="railvti")
def main() -> None:
    """railvti: vertical vehicle-track interaction dynamics."""


# --- scenario and vehicle commands (foundation) ---


# --- track commands (static, receptance) ---


# --- irregularity commands (profile) ---


if __name__ == "__main__":  # pragma: no cover
    main()
