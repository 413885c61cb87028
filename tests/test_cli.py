"""The texsim command line: --help, info, and one-line errors with exit code 2."""

import subprocess
import sys

from sampling.cli import main


def test_help_lists_subcommands(capsys):
    assert main([]) == 0
    assert "info" in capsys.readouterr().out


def test_info_prints_versions(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("texsim ") and "warp " in out and "device cpu" in out


def test_unknown_subcommand_is_one_line_exit_2(capsys):
    assert main(["frobnicate"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("texsim: error:")


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "sampling.cli", "--help"], capture_output=True, text=True, check=True)
    assert "texsim" in out.stdout
