"""The ``analysis`` section of the configuration (:class:`trainer.params.AnalysisParams`, where
the configuration, below the studies, can import it)."""
from __future__ import annotations

from trainer.params import AnalysisParams

__all__ = ["AnalysisParams"]
