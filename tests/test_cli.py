"""The CLI: --version, --help of every verb, one-line errors."""
from __future__ import annotations

import subprocess
import sys

import pytest

from srmyade import __version__
from srmyade.cli import main

VERBS = [["ct", "segment"], ["morph"], ["sh", "fit"], ["sh", "import-anm"], ["sh", "degree-study"],
         ["generate"], ["build"], ["run", "dst"], ["run", "ucs"], ["analyze"], ["pipeline"], ["demo"]]


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"srmyade {__version__}"


@pytest.mark.parametrize("verb", VERBS, ids=[" ".join(v) for v in VERBS])
def test_every_verb_has_help(verb, capsys):
    with pytest.raises(SystemExit) as exc:
        main([*verb, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: srmyade " + " ".join(verb))
    assert "not built yet" not in out


def test_console_script_and_module_entry_point():
    out = subprocess.run([sys.executable, "-m", "srmyade", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and __version__ in out.stdout


def test_bad_config_is_a_one_line_error(tmp_path, capsys):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("base: demo\nbox: {diameter_mm: -1}\n")
    rc = main(["pipeline", str(cfg), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1 and "box.diameter_mm" in err[0]
