"""Silence the three messages every fit printed that are not problems, and nothing else.

- Lightning's tip advertising a logging service (an INFO record of its ``rank_zero``
  logger), turned off by a logging filter on exactly that record;
- the ``LeafSpec`` deprecation that torch raises from inside Lightning's own pytree code
  (Lightning's to fix, not a user's);
- Lightning's note that the module's ``on_after_batch_transfer`` takes precedence over the
  DataModule's: intended here (the DataModule counts batches before the transfer, the
  module augments after it; docs/design.md §2).

Every other warning stays visible.
"""

import logging
import warnings

TIP_PREFIX = "💡 Tip:"
KNOWN_WARNINGS = (
    r"`isinstance\(treespec, LeafSpec\)` is deprecated",
    r"You have overridden `on_after_batch_transfer` in `LightningModule` but have passed in a `LightningDataModule`",
)
"""Regular expressions matching the start of each silenced warning's message."""


class _DropTip(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.getMessage()).startswith(TIP_PREFIX)


_TIP_FILTER = _DropTip()


def silence_known_messages() -> None:
    """Install the filters (idempotent)."""
    for name in ("lightning.pytorch.utilities.rank_zero", "lightning.pytorch"):
        logger = logging.getLogger(name)
        if _TIP_FILTER not in logger.filters:
            logger.addFilter(_TIP_FILTER)
        for handler in logger.handlers:
            if _TIP_FILTER not in handler.filters:
                handler.addFilter(_TIP_FILTER)
    for pattern in KNOWN_WARNINGS:
        warnings.filterwarnings("ignore", message=pattern)
