"""Training every learned part of a detector model, in order, from one random stream."""

from __future__ import annotations

import dataclasses

import numpy as np


def train_detector(images, *, settings=None, second_stage: bool = True, links: bool = True, degraded: int = 0,
                   rng=None, progress: bool = False, info: dict | None = None, base=None):
    """Train the detector model's stages on annotated images.

    1. the first stage, HOG + linear SVM with hard-negative mining (the paper's,
       :func:`mechrec.vision.train`);
    2. the second stage, boosted trees that verify and re-centre its candidates
       (:func:`mechrec.vision.joints._train_verifier.train_verifier`), unless
       ``second_stage`` is False;
    3. the connection classifier (:func:`mechrec.vision.links._train.train_links`)
       on the detections of the first two, unless ``links`` is False. When the
       images show too few detected joint pairs of one kind to train it, the model
       has none (recognition then uses the paper's geodesic strengths) and
       ``info["links_skipped"]`` says why.

    With ``degraded`` > 0 every stage also trains on that many blurred, faded,
    noisy copies of each image (:mod:`mechrec.vision._degrade`), drawn first from
    the generator.

    With ``base`` (a :class:`DetectorModel` with a second stage), only the second
    stage is fitted, on ``base``'s first stage: the model is ``base`` with that second
    stage, and ``base``'s connection classifier and everything else kept (the way to
    teach the verifier real drawings without moving a first stage trained on
    synthetic ones, ``docs/real/README.md``).

    The stages draw from one generator in this order, so a model trained with
    ``links=False`` has the same first two stages as one trained with it (and
    ``degraded=0`` draws nothing for the copies).

    Raises
    ------
    ValueError
        When the images cannot train one of the detector's stages (a single class of samples).
    """
    from mechrec.vision.joints._train import train

    rng = np.random.default_rng(rng)
    if degraded:
        from mechrec.vision._degrade import with_degraded

        images = with_degraded(images, degraded, rng)
        info = {**(info or {}), "degraded_copies": degraded}
    if base is not None:
        from mechrec.vision.joints._train_verifier import train_verifier

        verifier = train_verifier(images, base, rng=rng, progress=progress)
        # the first stage's own record stays; this training is recorded beside it (and the
        # card, which names the base's version, does not carry over)
        return dataclasses.replace(base, verifier=verifier, card={},
                                   info={**base.info, "second_stage_shift": verifier.shift,
                                         "second_stage_training": info or {}})
    model = train(images, settings=settings, rng=rng, progress=progress, info=info)
    if second_stage:
        from mechrec.vision.joints._train_verifier import train_verifier

        verifier = train_verifier(images, model, rng=rng, progress=progress)
        model = dataclasses.replace(model, verifier=verifier, info={**model.info, "second_stage_shift": verifier.shift})
    if links:
        from mechrec.vision.links._train import train_links

        try:
            model = dataclasses.replace(model, links=train_links(images, model, rng=rng, progress=progress))
        except ValueError as exc:  # too few images to see both kinds of pair: the paper's strengths serve
            model = dataclasses.replace(model, info={**model.info, "links_skipped": str(exc)})
    return model
