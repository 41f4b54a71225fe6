"""The shipped model on real figures (data/real/): the ones it recognises at rank 1 today must stay so.

The list is the figures whose truth is the first candidate of ``mechrec recognize FIGURE``
(seed 0, the shipped model) as measured in docs/real/; a change that loses one of them
fails here. Grow it as recognition on real figures improves.
"""

from pathlib import Path

import pytest

from mechrec.model import first_match, load_annotation
from mechrec.recognition import recognize_image

REAL = Path(__file__).resolve().parents[2] / "data" / "real"
RANK_1 = ["birglen-fourbar-gui-old", "chebyshevlinkage-anim-b", "chebyshevlinkage-scheme",
          "exudyn-open-closed-loop-fourbar", "fourbarvis-screenshot", "g36maid-fourbar-demo",
          "hiroloquy-jansen-oneleg-000", "levers-lambda-b", "modelica-planarloops",
          "moorepants-holonomic-four-bar-plot", "pmksweb-click-fourbar", "robincpc-fourbarinfo",
          "siliconwit-fourbar-space-120", "siliconwit-fourbar-space-60", "siliconwit-toggle-clamp",
          "vlfourbar-acccg", "vlfourbar-grashof", "vlfourbar-position", "vlnongrashof-chebyshev",
          "vlnongrashof-pos3"]


@pytest.mark.parametrize("stem", RANK_1)
def test_the_shipped_model_recognises_a_real_figure_at_rank_1(stem):
    truth = load_annotation(REAL / f"{stem}.json").mechanism
    rec = recognize_image(REAL / f"{stem}.png", rng=0)
    assert first_match([c.mechanism for c in rec.candidates], truth) == 1
