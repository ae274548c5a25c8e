"""One detector's entry in a summary's ``detectors``: what a flown run
(:mod:`fdd_harness.experiments.simulate`) and a replay (:mod:`fdd_harness.experiments.replay`)
both write, built here once. It imports no plant: a replay never loads JSBSim."""

from __future__ import annotations

import numpy as np

from fdd_harness.detectors.base import DetectorResult
from fdd_harness.scoring import RunScore


def detector_entry(det: DetectorResult, planned, t_s: np.ndarray,
                   scores: RunScore | None, **extra) -> dict:
    """One detector's entry in a summary's ``detectors``, a flown run's and a replay's alike:
    method, modes, status, cost, covariance repairs, its scores (``scores``; a replay without
    the truth has none), ``extra`` fields, effective settings, origin and onboard model.
    ``planned``: the detector as planned (its ``detector`` and ``model``)."""
    out = {"method": det.method, "modes": list(det.modes),
           "status": "failed" if det.failed_at else "ok"}
    if det.failed_at:
        out["reason"] = det.reason(t_s)
    out.update(det.cost())
    out["filter_repairs"] = det.repairs
    if scores is not None:
        out.update(scores.as_dict())
    out.update(extra)
    out["settings"] = det.settings
    out["origin"] = planned.detector.origin
    out["onboard_model"] = planned.model.describe()
    return out


def failed_entry(planned, reason: str) -> dict:
    """The entry of a detector that could not even start (a broken plug-in)."""
    return {"method": planned.detector.name, "status": "failed", "reason": reason,
            "origin": planned.detector.origin}
