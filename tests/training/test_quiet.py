"""Exactly the three known-benign messages are silenced; other warnings and records pass."""

import logging
import warnings

from wakeml.training.quiet import silence_known_messages


def test_the_known_warnings_are_dropped_and_others_kept():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        silence_known_messages()
        warnings.warn("`isinstance(treespec, LeafSpec)` is deprecated, use ...", FutureWarning, stacklevel=1)
        warnings.warn(
            "You have overridden `on_after_batch_transfer` in `LightningModule` but have passed in a "
            "`LightningDataModule`. It will use the implementation from `LightningModule` instance.",
            UserWarning,
            stacklevel=1,
        )
        warnings.warn("You have overridden `on_before_batch_transfer` in both", UserWarning, stacklevel=1)
        warnings.warn("a real problem", UserWarning, stacklevel=1)
    assert [str(w.message) for w in caught] == [
        "You have overridden `on_before_batch_transfer` in both",
        "a real problem",
    ]


def test_only_the_tip_record_is_dropped(caplog):
    silence_known_messages()
    logger = logging.getLogger("lightning.pytorch.utilities.rank_zero")
    with caplog.at_level(logging.INFO, logger="lightning.pytorch.utilities.rank_zero"):
        logger.info("💡 Tip: For seamless cloud logging, try installing a service")
        logger.info("GPU available: False, used: False")
    assert [r.getMessage() for r in caplog.records] == ["GPU available: False, used: False"]
