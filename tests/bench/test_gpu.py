"""The GPU check's code path, run on the CPU at a small size (no card is needed to test it)."""

import torch

from wakeml.bench import gpu


def test_the_check_runs_and_names_what_it_measured(tmp_path, capsys):
    status = gpu.main(
        ["--device", "cpu", "--out", str(tmp_path), "--steps", "1", "--batches", "2", "--batch-size", "2"]
    )
    assert status == 0
    text = (tmp_path / "gpu_check.md").read_text()
    assert "| cpu | 2 |" in text and "scenes_per_s" in text
    # The CPU against itself: every layer identical, so within the tolerance.
    assert "| image | 0 | True |" in text and "False" not in text
    assert "train streaming, simulated on cpu" in text and "h of training on this card" in text
    assert "`scripts/table3_gpu.sh` on this card: the export" in text and "alexnet_seed" in text


def test_without_cuda_it_says_so_and_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert gpu.main(["--out", str(tmp_path)]) == 2
    assert "no CUDA device" in capsys.readouterr().err
    assert not (tmp_path / "gpu_check.md").exists()
