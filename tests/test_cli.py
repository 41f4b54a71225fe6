import subprocess
import sys

import pytest

from mechrec.cli import build_parser, command_names


def test_every_command_has_help_text():
    names = command_names()
    assert "analyze" in names
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name in names:
        assert sub.choices[name].description, name
        help_line = next(a.help for a in sub._choices_actions if a.dest == name)
        assert help_line and len(help_line) > 10, name


@pytest.mark.parametrize("name", command_names())
def test_command_help_runs(name):
    proc = subprocess.run([sys.executable, "-m", "mechrec", name, "--help"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0 and "usage: mechrec" in proc.stdout


def test_unknown_command_is_one_line_exit_2():
    proc = subprocess.run([sys.executable, "-m", "mechrec", "frobnicate"], capture_output=True, text=True)
    assert proc.returncode == 2 and "invalid choice" in proc.stderr and "Traceback" not in proc.stderr


def test_an_argument_holding_a_line_break_still_gives_a_one_line_error():
    proc = subprocess.run([sys.executable, "-m", "mechrec", "analyze", "x.json", "--a\nb"], capture_output=True,
                          text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "unrecognized arguments: --a\\nb" in proc.stderr
