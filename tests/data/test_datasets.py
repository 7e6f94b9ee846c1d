import itertools
from types import SimpleNamespace

import lightning as L
import pytest
import torch
from torch.utils.data import DataLoader

from wakeml.data import DataConfig, GridSelection, SceneStream, StreamSampling, SynthWakeGrid, WakeDataModule
from wakeml.data.datasets import GridBatches
from wakeml.errors import ParameterError
from wakeml.simulator import SimConfig

from ..conftest import SMALL_SIM


def _stream(**kwargs) -> SceneStream:
    return SceneStream(StreamSampling(), "noisy", 3, SMALL_SIM, seed=7, **kwargs)


def _first_batches(dataset, workers: int, count: int) -> list[tuple[torch.Tensor, torch.Tensor]]:
    loader = DataLoader(dataset, batch_size=None, num_workers=workers)
    return list(itertools.islice(iter(loader), count))


def test_stream_is_the_same_for_0_1_and_2_workers():
    runs = [_first_batches(_stream(), workers, 4) for workers in (0, 1, 2)]
    for run in runs[1:]:
        for batch, reference in zip(run, runs[0], strict=True):
            assert all(torch.equal(a, b) for a, b in zip(batch, reference, strict=True))
    assert runs[0][0][0].shape == (3, 1, 57, 57)


def test_no_scene_repeats_across_workers_or_ranks():
    def seeds(stream: SceneStream, batches: int) -> list[int]:
        return [scene.seed for b in range(batches) for scene, _ in stream.scenes(stream.global_batch(b))]

    single = seeds(_stream(), 40)
    ranks = [seeds(_stream(rank=r, world_size=2), 20) for r in (0, 1)]
    assert len(set(single)) == len(single)
    assert not set(ranks[0]) & set(ranks[1])
    assert set(ranks[0]) | set(ranks[1]) == set(single)


def test_stream_draws_every_class_and_continuous_values():
    grid_stream = _stream()
    labels = {label for b in range(60) for _, label in grid_stream.scenes(b)}
    assert labels == set(range(10))
    # runs of scenes_per_wake samples share a wake, and nothing else
    first = [scene for scene, _ in grid_stream.scenes(0)] + [scene for scene, _ in grid_stream.scenes(1)]
    assert len({(s.ship, s.ship_speed, s.heading) for s in first[:4]}) == 1
    assert len({s.seed for s in first[:4]}) == 4
    continuous = SceneStream(StreamSampling(mode="continuous"), "noise_free", 4, SMALL_SIM, seed=1)
    scene, _ = continuous.scenes(0)[0]
    assert scene.heading not in (0.0, 22.5) and 3.0 <= scene.wind_speed <= 6.0


def test_a_stream_started_later_continues_the_same_sequence():
    whole = _first_batches(_stream(), 0, 5)
    resumed = _first_batches(_stream(start_batch=3), 2, 2)
    for batch, reference in zip(resumed, whole[3:], strict=True):
        assert all(torch.equal(a, b) for a, b in zip(batch, reference, strict=True))


def test_grid_batches_are_the_split_in_order():
    grid = SynthWakeGrid(GridSelection(ships=["hsc_ii"], incidences=[20.0], wind_speeds=[3.0], limit=20))
    dataset = GridBatches(grid, grid.indices("test"), "noise_free", 4, SMALL_SIM)
    assert len(dataset) == -(-len(grid.indices("test")) // 4)
    images, labels, _ = dataset[0]
    assert images.shape == (len(dataset.positions(0)), 1, 57, 57) and set(labels.tolist()) == {7}
    with pytest.raises(IndexError):
        dataset[len(dataset)]


def _module(**data) -> WakeDataModule:
    config = dict(
        batch_size=4, ships=["tanker_i", "hsc_ii"], incidences=[20.0], wind_speeds=[3.0], limit=None, **data
    )
    return WakeDataModule(config, SMALL_SIM)


def test_variants_share_their_test_scenes():
    module = _module(test_variants=["noise_free", "noisy", "denoised"])
    loaders = module.test_dataloader()
    assert len(loaders) == 3
    batches = [next(iter(loader)) for loader in loaders]
    assert all(torch.equal(batches[0][1], b[1]) for b in batches)
    assert not torch.equal(
        batches[0][0], batches[1][0]
    )  # noise-free against noisy: the same scenes, with speckle
    val = next(iter(module.val_dataloader()))[0]
    assert torch.equal(val, next(iter(_module().val_dataloader()))[0])  # fixed and seeded


def test_bad_data_settings_fail_clearly():
    with pytest.raises(
        ParameterError, match=r"data\.variant = 'clean' is not one of: noise_free, noisy, denoised"
    ):
        _module(variant="clean")
    with pytest.raises(ParameterError, match=r"data\.source = 'files'"):
        _module(source="files")
    with pytest.raises(ParameterError, match="simulates in the main process"):
        _module(sim_device="cuda", num_workers=2)


class _Recorder(L.LightningModule):
    """Records a fingerprint of every training batch it sees."""

    def __init__(self):
        super().__init__()
        self.layer = torch.nn.Linear(1, 1)
        self.seen: list[float] = []

    def training_step(self, batch, batch_idx):
        images, *_ = batch
        self.seen.append(float(images.double().sum()))
        return self.layer(images.mean().reshape(1, 1)).sum()

    def validation_step(self, batch, batch_idx):
        """None: the data module brings a validation split, which these tests do not run."""

    def configure_optimizers(self):
        return torch.optim.SGD(self.parameters(), lr=0.0)


def _trainer(root, steps: int) -> L.Trainer:
    return L.Trainer(
        max_steps=steps,
        limit_val_batches=0,
        logger=False,
        enable_checkpointing=False,  # the test saves the one checkpoint it resumes from
        enable_progress_bar=False,
        enable_model_summary=False,
        default_root_dir=root,
        accelerator="cpu",
    )


def test_resuming_from_a_checkpoint_continues_the_stream(tmp_path):
    straight = _Recorder()
    _trainer(tmp_path / "a", 5).fit(straight, datamodule=_module(source="stream"))
    first = _Recorder()
    trainer = _trainer(tmp_path / "b", 3)
    trainer.fit(first, datamodule=_module(source="stream"))
    checkpoint = tmp_path / "three.ckpt"
    trainer.save_checkpoint(checkpoint)
    resumed = _Recorder()
    _trainer(tmp_path / "b", 5).fit(resumed, datamodule=_module(source="stream"), ckpt_path=checkpoint)
    assert first.seen == straight.seen[:3]
    assert resumed.seen == straight.seen[3:]


def test_grid_training_order_covers_the_train_split_in_wake_sharing_runs():
    module = _module(stream={"scenes_per_wake": 4})
    order = module.split_order("train", 0)
    assert sorted(order) == module.grid.indices("train")
    wakes = [module.grid.full_index(i) // 48 for i in order]
    runs = sum(1 for a, b in itertools.pairwise(wakes) if a != b) + 1
    assert runs <= len(order) / 2  # scenes come in runs that share a wake
    assert len({module.grid.label(i) for i in order[:32]}) == 2  # and the classes are mixed


def test_validation_and_test_batches_mix_the_classes():
    config = dict(batch_size=16, incidences=[20.0], wind_speeds=[3.0])
    module = WakeDataModule(config, SMALL_SIM)
    for split in ("val", "test"):
        dataset = module.split_batches(split, "noise_free")
        labels = {module.grid.label(i) for i in dataset.positions(0)}
        assert len(labels) >= 4, split  # grid order would give one ship only
    assert module.split_order("val", 0) != module.split_order("val", 1)
    assert sorted(module.split_order("val", 1)) == module.grid.indices("val")


def test_the_stream_is_sharded_by_the_trainers_rank():
    module = _module(source="stream")
    module.trainer = SimpleNamespace(global_rank=1, world_size=2)
    stream = module.train_dataset()
    assert (stream.rank, stream.world_size) == (1, 2)
    alone = _module(source="stream").train_dataset()
    assert (alone.rank, alone.world_size) == (0, 1)


def test_the_sim_settings_are_parsed_once_whatever_form_they_come_in():
    config = SimConfig.from_mapping(SMALL_SIM)
    grid = SynthWakeGrid(GridSelection(ships=["hsc_ii"], limit=4))
    for sim in (SMALL_SIM, config):
        assert GridBatches(grid, [0, 1], "noisy", 2, sim).sim == config
        assert _stream().sim == config and WakeDataModule({}, sim).sim == config
    assert WakeDataModule().sim == SimConfig()


def test_the_stream_settings_are_typed_and_take_the_data_ships():
    config = DataConfig.from_mapping(
        {"ships": ["hsc_ii", "tanker_i"], "stream": {"mode": "continuous", "seed": 3}}
    )
    assert config.stream == StreamSampling(mode="continuous", ships=("hsc_ii", "tanker_i"))
    assert config.stream_seed == 3 and config.ships == ("hsc_ii", "tanker_i")
    chosen = DataConfig.from_mapping({"ships": ["hsc_ii"], "stream": {"ships": ["cargo_i"]}})
    assert chosen.stream.ships == ("cargo_i",)
    assert DataConfig.from_mapping(config.to_dict()) == config


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"stream": {"speed": 3}}, r"unknown key\(s\) \['data.stream.speed'\]"),
        ({"colour": "red"}, r"unknown key\(s\) \['data.colour'\]"),
        ({"stream": {"wind_speed": [3.0]}}, r"data\.stream\.wind_speed = \[3.0\] must be two values"),
        ({"stream": {"wind_speed": [3.0, 30.0]}}, r"data\.stream\.wind_speed = 30.0 m/s is outside"),
        ({"stream": {"scenes_per_wake": 0}}, r"data\.stream\.scenes_per_wake = 0 must be at least 1"),
    ],
)
def test_bad_stream_settings_fail_by_their_full_key(data, message):
    with pytest.raises(ParameterError, match=message):
        DataConfig.from_mapping(data)


def test_a_continuous_stream_solves_its_wakes_directly_unless_told_to_rotate():
    grid_mode = SceneStream(StreamSampling(), "noise_free", 2, SMALL_SIM)
    continuous = SceneStream(StreamSampling(mode="continuous"), "noise_free", 2, SMALL_SIM)
    told = SceneStream(
        StreamSampling(mode="continuous"), "noise_free", 2, {**SMALL_SIM, "wake": {"rotate": True}}
    )
    assert grid_mode.sim.wake.rotate is None  # the fft solver rotates by default
    assert continuous.sim.wake.rotate is False
    assert told.sim.wake.rotate is True
