"""Start-up stays light: importing the package, or the command line's help and analyze, loads no
vision, optimisation or web stack (checked in a fresh interpreter through ``sys.modules``)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("skimage", "sklearn", "scipy.optimize", "fastapi", "dask", "matplotlib", "pymoo", "mechrec.vision",
         "mechrec.evolve", "mechrec.web")
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "four-bar.json"


def _loaded(code: str) -> set[str]:
    script = f"import sys, json\n{code}\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    return set(json.loads(out.splitlines()[-1]))


@pytest.mark.parametrize("code", [
    "import mechrec",
    "import contextlib, io\nfrom mechrec.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
    "    try:\n        main(['--help'])\n    except SystemExit:\n        pass",
    f"import contextlib, io\nfrom mechrec.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
    f"    assert main(['analyze', {str(EXAMPLE)!r}]) == 0",
], ids=["import", "help", "analyze"])
def test_start_up_loads_no_heavy_stack(code):
    loaded = _loaded(code)
    assert not {m for m in loaded for h in HEAVY if m == h or m.startswith(h + ".")}


def test_the_lazy_names_of_the_package_are_the_models():
    import mechrec
    from mechrec.model import Mechanism

    assert mechrec.Mechanism is Mechanism
    with pytest.raises(AttributeError):
        mechrec.no_such_name  # noqa: B018


@pytest.mark.parametrize(("command", "env", "numba"), [
    ("recognize", {}, False), ("detect", {}, False), ("recognize", {"MECHREC_NO_NUMBA": "0"}, True)])
def test_one_figure_commands_leave_numba_unloaded_unless_asked(command, env, numba, tmp_path, monkeypatch):
    """Loading the compiled kernels costs one figure more than they save; ``MECHREC_NO_NUMBA=0`` still asks for them."""
    pytest.importorskip("numba")
    for k, v in {"MECHREC_NO_NUMBA": "", **env}.items():
        monkeypatch.setenv(k, v)
    figure = Path(__file__).resolve().parents[1] / "examples" / "four-bar.png"
    code = (f"import contextlib, io\nfrom mechrec.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
            f"    main([{command!r}, {str(figure)!r}, '--json', {str(tmp_path / 'out.json')!r}])")
    loaded = _loaded(code)
    assert ("numba" in loaded) == numba
    # not on one figure's path (scipy.ndimage alone costs a command 0.15-0.23 s: mechrec.vision._filters)
    assert not {"networkx", "scipy.sparse.csgraph", "scipy.ndimage", "matplotlib", "sklearn"} & loaded
    assert json.loads((tmp_path / "out.json").read_text())
