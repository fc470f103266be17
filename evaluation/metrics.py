"""All metrics of one run, from the log and the backend's estimate, as a flat dict."""

from __future__ import annotations

from toolkit.backend import Estimate
from toolkit.config.experiment import MetricsConfig
from toolkit.types import Log


def evaluate_estimate(log: Log, estimate: Estimate, config: MetricsConfig) -> dict[str, float]:
    """Compute the configured metrics of ``estimate`` against ``log``'s reference.

    Parameters
    ----------
    log : Log
        The input log; trajectory metrics need ``log.reference``.
    estimate : Estimate
        The backend's output, one pose per log step.
    config : MetricsConfig
        Which metrics, with which settings.

    Returns
    -------
    dict of str to float
        Keys from :meth:`AteResult.as_dict` and :meth:`RpeResult.as_dict`, plus
        ``path_length_m``. Empty of ATE/RPE keys where the log has no reference.
    """
    from evaluation.ate import ate
    from evaluation.rpe import rpe

    out: dict[str, float] = {"path_length_m": estimate.trajectory.path_length()}
    if log.reference is None:
        return out
    if len(estimate.trajectory) != len(log.reference):
        raise ValueError(
            f"estimate has {len(estimate.trajectory)} poses for a log of {len(log.reference)} steps"
        )
    if config.ate is not None:
        out.update(ate(log.reference, estimate.trajectory, align=config.ate.align).as_dict())
    if config.rpe is not None:
        result = rpe(log.reference, estimate.trajectory, delta=config.rpe.delta,
                     unit=config.rpe.unit, pairs_from=config.rpe.pairs_from)
        out.update(result.as_dict())
    return out
