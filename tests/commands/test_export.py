import numpy as np
import pytest

from mechrec.cli import main
from mechrec.mechanics._export import WorldFrame, pmks_to_mechanism
from mechrec.model import Annotation, get_topology, save_annotation


def write(tmp_path, name, rng=2):
    mech = get_topology(name).mechanism(rng=rng)
    path = tmp_path / f"{name}.json"
    save_annotation(path, Annotation(mech, width=800, height=600))
    return path, mech


def test_pmks_to_stdout_parses_back(tmp_path, capsys):
    path, mech = write(tmp_path, "watt-binary-ground")
    assert main(["export", str(path), "--format", "pmks", "--scale", "0.2"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("M[") and "L[ground, link_" in text
    back = pmks_to_mechanism(text, WorldFrame.for_mechanism(mech, scale=0.2))
    assert back.bodies == mech.bodies and back.ground == mech.ground
    np.testing.assert_allclose(back.positions, mech.positions, atol=1e-6)


@pytest.mark.parametrize("fmt, suffix", [("dxf", ".dxf"), ("svg", ".svg"), ("pylinkage", ".py")])
def test_formats_to_files(tmp_path, capsys, fmt, suffix):
    path, mech = write(tmp_path, "four-bar")
    out = tmp_path / f"m{suffix}"
    assert main(["export", str(path), "--format", fmt, "--out", str(out)]) == 0
    text = out.read_text()
    if fmt == "dxf":
        import ezdxf

        assert len(ezdxf.readfile(out).modelspace().query("CIRCLE")) == mech.n_joints
    elif fmt == "svg":
        assert text.startswith("<svg") and text.count("<circle") == mech.n_joints
    else:
        compile(text, str(out), "exec")
        assert "RRRDyad" in text and "Crank(" in text


def test_pylinkage_refuses_a_triad(tmp_path, capsys):
    path, _ = write(tmp_path, "stephenson-chain-ground", rng=11)
    assert main(["export", str(path), "--format", "pylinkage"]) == 2
    err = capsys.readouterr().err
    assert "triad" in err and err.count("\n") == 1


def test_bad_scale_and_input_protection(tmp_path, capsys):
    path, _ = write(tmp_path, "four-bar")
    before = path.read_text()
    assert main(["export", str(path), "--format", "svg", "--scale", "-1"]) == 2
    assert main(["export", str(path), "--format", "svg", "--out", str(path)]) == 2
    assert "will not write over it" in capsys.readouterr().err
    assert path.read_text() == before


@pytest.mark.parametrize("command", [["export", "--format", "svg"], ["simulate", "--steps", "4"]])
def test_the_image_an_annotation_describes_is_never_written_over(tmp_path, capsys, command):
    mech = get_topology("four-bar").mechanism(rng=2)
    path = tmp_path / "fig.json"
    save_annotation(path, Annotation(mech, image="fig.png", width=800, height=600))
    image = tmp_path / "fig.png"
    image.write_bytes(b"\x89PNG not really")
    out = image if command[0] == "export" else tmp_path / "fig.gif"
    if command[0] == "simulate":
        out.write_bytes(b"GIF89a not really")
        save_annotation(path, Annotation(mech, image="fig.gif", width=800, height=600))
    before = out.read_bytes()
    assert main([command[0], str(path), *command[1:], "--out", str(out)]) == 2
    assert "will not write over it" in capsys.readouterr().err
    assert out.read_bytes() == before
