"""Documentation that is checked against the code: the CLI reference."""

from conftest import ROOT

from uvtool.cli.reference import reference


def test_cli_reference_is_current():
    # regenerate with: python -m uvtool.cli.reference > docs/cli.md
    assert (ROOT / "docs" / "cli.md").read_text() == reference()


def test_cli_reference_covers_every_command():
    from uvtool.cli.main import COMMANDS

    text = (ROOT / "docs" / "cli.md").read_text()
    for name in COMMANDS:
        assert f"## uvtool {name}\n" in text and f"Usage: uvtool {name} " in text
