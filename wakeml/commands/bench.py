"""``python -m wakeml bench``: the simulator and training measured, side by side (``configs/bench.yaml``)."""

from tqdm import tqdm

from wakeml.bench import BenchSettings, run_bench
from wakeml.config import compose_config, to_container
from wakeml.io import check_writable
from wakeml.reporting.tables import Report


def run(overrides: list[str]) -> int:
    """Compose ``bench.yaml`` with ``overrides``, check it, run the sections; returns the exit status."""
    settings = BenchSettings.from_mapping(to_container(compose_config("bench", overrides)))
    check_writable("out_dir", settings.out_dir)
    with tqdm(total=len(settings.sections), unit="section", desc="bench") as progress:

        def start(name: str, announcement: str) -> None:
            progress.set_description(f"bench: {name}")
            tqdm.write(f"bench: {announcement}")

        def done(report: Report) -> None:
            show(report)
            progress.update(1)

        run_bench(settings, on_report=done, on_start=start)
    return 0


def show(report: Report) -> None:
    """Print a section's report and the files it wrote."""
    tqdm.write(report.text)
    tqdm.write(f"wrote {', '.join(str(path) for path in report.paths)}")
