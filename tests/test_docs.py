"""Documentation that is checked against the code: the CLI reference."""

import subprocess
import sys

from conftest import ROOT


def test_cli_reference_is_current():
    # regenerate with: python -m uvtool.cli.reference > docs/cli.md
    # (in a fresh interpreter: click caches a command's help option the first time a context is
    # made for it, so a test that invoked a command outside the group would change its help here)
    out = subprocess.run([sys.executable, "-m", "uvtool.cli.reference"], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout
    assert (ROOT / "docs" / "cli.md").read_text() == out


def test_cli_reference_covers_every_command():
    from uvtool.cli.main import COMMANDS

    text = (ROOT / "docs" / "cli.md").read_text()
    for name in COMMANDS:
        assert f"## uvtool {name}\n" in text and f"Usage: uvtool {name} " in text
