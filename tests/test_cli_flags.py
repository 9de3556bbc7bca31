"""Library parameter names become the failing command's flags (``cli/common.py``): one default
table, :data:`PARAMETER_FLAGS`, and per-command overrides, :data:`COMMAND_FLAGS`."""

from __future__ import annotations

import pytest

from hexaload.cli.common import COMMAND_FLAGS, PARAMETER_FLAGS, cli_message, command_flags
from hexaload.validation import ParameterError, check_int
from tests.hostile import assert_refused, cli


def _commands() -> dict[str, set[str]]:
    """Every command (``"campaign plan"``) and its option flags."""
    import typer.main

    from hexaload.cli.main import app

    found: dict[str, set[str]] = {}

    def walk(cmd, prefix):
        for name, sub in getattr(cmd, "commands", {}).items():
            full = f"{prefix}{name}"
            if hasattr(sub, "commands"):
                walk(sub, full + " ")
            else:
                found[full] = {o for p in sub.params for o in getattr(p, "opts", ()) if o.startswith("--")}

    walk(typer.main.get_command(app), "")
    return found


def test_every_override_is_a_flag_of_its_command_and_differs_from_the_default():
    commands = _commands()
    assert COMMAND_FLAGS
    for command, overrides in COMMAND_FLAGS.items():
        assert command in commands, command
        for parameter, flag in overrides.items():
            assert flag in commands[command], (command, flag)
            assert PARAMETER_FLAGS.get(parameter) != flag, (command, parameter)


def test_every_default_flag_is_a_flag_of_some_command():
    flags = set().union(*_commands().values())
    assert sorted(f for f in set(PARAMETER_FLAGS.values()) if f not in flags) == []


def test_a_parameter_maps_per_command():
    exc = ParameterError("n_samples", "n_samples must be an integer in [1, 10], got 11")
    assert cli_message(exc, "calibrate") == "--samples must be an integer in [1, 10], got 11"
    assert cli_message(exc, "tolerance") == "--n must be an integer in [1, 10], got 11"
    assert cli_message(exc) == "--n must be an integer in [1, 10], got 11"
    # an argument list: the command is read from its leading words
    assert cli_message(exc, ["calibrate", "--out", "x", "--samples", "11"]).startswith("--samples ")
    assert cli_message(exc, ["tolerance", "--design", "calibrate"]).startswith("--n ")
    # the assignments inside a message as well
    other = ValueError("too many rigs; pass n_samples=5 or fewer")
    assert cli_message(other, "calibrate") == "too many rigs; pass --samples 5 or fewer"
    assert cli_message(other, "tolerance") == "too many rigs; pass --n 5 or fewer"


def test_the_longest_command_entry_wins(monkeypatch):
    monkeypatch.setitem(COMMAND_FLAGS, "campaign", {"plan": "--campaign-plan"})
    monkeypatch.setitem(COMMAND_FLAGS, "campaign simulate", {"plan": "--plan-file"})
    assert command_flags(["campaign", "simulate", "--plan", "p.csv"])["plan"] == "--plan-file"
    assert command_flags(["campaign", "analyze", "--plan", "p.csv"])["plan"] == "--campaign-plan"
    assert command_flags(["campaigns"])["plan"] == PARAMETER_FLAGS["plan"]
    with pytest.raises(ParameterError) as info:
        check_int(0, "plan", 1)
    assert cli_message(info.value, "campaign simulate").startswith("--plan-file must be")


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["calibrate", "--out", "{tmp}/c", "--samples", "999999999"], "--samples must be an integer in [1, 100000]"),
        (["tolerance", "--design", "baseline", "--n", "999999999", "--out", "{tmp}/t"],
         "--n must be an integer in [1, 100000]"),
    ],
)
def test_the_command_line_names_the_flag_of_the_failing_command(args, flag, tmp_path):
    assert_refused(cli(*(a.format(tmp=tmp_path) for a in args)), flag)
    assert list(tmp_path.iterdir()) == []
