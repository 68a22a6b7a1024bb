"""Runs per second of a sweep of paper 7.3's noise study (30 s simulated per run, one noise
seed per run): batched fused runs on a 2-worker Dask LocalCluster against a plain Dask map of
single runs on the same cluster, and, in this process, batched against one run at a time.
All in this run, threads pinned to 1.

    python benchmarks/sweeps.py            # 1000 runs (target: <= 10 s on 2 cores)
    python benchmarks/sweeps.py --smoke    # 16 runs, batched in CasADi's VM (no C compile)

The workers are warmed first (one small sweep builds and compiles the batched loop on each;
its time is printed as the cold start), then the timed sweep of new seeds runs end to end
(tasks, Parquet parts, summary and plots). Then, in this process: where a batched run's CPU
time goes (vectors and noise, simulation, metrics and checks, rows, Parquet), by cProfile.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.sweep.execute import run_batch, run_single  # noqa: E402
from cosim.sweep.runner import CLUSTER_CONFIG, run_sweep  # noqa: E402
from cosim.sweep.spec import load_sweep  # noqa: E402

SWEEP = ROOT / "studies" / "paper" / "7_3_noise_sweep.yaml"


def _sweep(count: int, start: int):
    sweep = load_sweep(SWEEP, seeds=count)
    sweep.file.sweep.seeds.start = start
    return sweep


PHASES = {  # where a batched run's time goes: function (as cProfile names it) -> label
    "_vectors": "run vectors and noise samples (numpy, per run)",
    "_same_as_built": "guard: the last run's vectors against its own built study",
    "run_fused_batch": "simulation: the compiled C loop over the batch (the field is inside the loop)",
    "_judged": "metrics and checks, vectorised over the batch",
    "outcome_row": "rows (one dict per run)",
}


def breakdown(sweep, points, size: int, compile: bool) -> dict[str, float]:
    """CPU seconds per run of each phase of one batched task (cProfile's cumulative times, so a
    little inflated for the Python parts), then the Parquet part its rows make."""
    import cProfile
    import pstats

    from cosim.sweep import dataset
    from cosim.sweep.runner import describe
    from cosim.sweep.execute import rows_frame

    prof = cProfile.Profile(timer=time.process_time)
    prof.enable()
    results = run_batch(sweep, points, size=size, compile=compile)
    prof.disable()
    stats = pstats.Stats(prof).stats
    out = {label: sum(v[3] for k, v in stats.items() if k[2] == name) / len(points) for name, label in PHASES.items()}
    total = sum(v[3] for k, v in stats.items() if k[2] == "run_batch") / len(points)
    columns = describe(sweep)[0]
    cpu = time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        dataset.write_part(Path(tmp), rows_frame([r for r, _ in results], columns, sweep.numeric_keys()))
    out["other (task set-up, plan look-up)"] = total - sum(out.values())
    out["Parquet: the rows as one DataFrame, one part per task"] = (time.process_time() - cpu) / len(points)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="16 runs instead of 1000, not compiled")
    parser.add_argument("--runs", type=int, default=None)
    args = parser.parse_args()
    runs = args.runs or (16 if args.smoke else 1000)
    singles = 2 if args.smoke else 16
    compile = not args.smoke
    local_runs = 16 if args.smoke else 64

    import dask
    from distributed import Client, LocalCluster

    with dask.config.set(CLUSTER_CONFIG):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            size = max(1, min(256, -(-runs // 8)))  # as run_sweep chooses: 4 tasks per worker
            t = time.perf_counter()
            run_sweep(_sweep(4 * min(size, 64), 100000), Path(tmp) / "warm", client=client, batch_size=min(size, 64),
                      compile=compile)
            cold = time.perf_counter() - t
            sweep = _sweep(runs, 0)
            t = time.perf_counter()
            outcome = run_sweep(sweep, Path(tmp) / "timed", client=client, compile=compile)
            batched = time.perf_counter() - t
            assert outcome.new_runs == runs and outcome.failed == 0, outcome.runs["error"].unique()
            points = _sweep(2 * singles, 200000).points()
            client.gather(client.map(run_single, [sweep] * 2, points[:2], pure=False))  # warm
            t = time.perf_counter()
            client.gather(client.map(run_single, [sweep] * len(points), points, pure=False))
            dask_map = time.perf_counter() - t
        local = _sweep(local_runs, 300000).points()
        run_batch(sweep, local[:2], size=local_runs, compile=compile)  # build and load the loop here too
        t, cpu = time.perf_counter(), time.process_time()
        run_batch(sweep, local, size=local_runs, compile=compile)
        one_batch, batch_cpu = time.perf_counter() - t, time.process_time() - cpu
        t = time.perf_counter()
        for p in local[:singles]:
            run_single(sweep, p)
        one_at_a_time = time.perf_counter() - t
        phases = breakdown(sweep, _sweep(local_runs, 400000).points(), local_runs, compile)
    finally:
        client.close()
        cluster.close()
    rate = runs / batched
    dask_rate = len(points) / dask_map
    local_rate = len(local) / one_batch
    single_rate = singles / one_at_a_time
    print(f"7.3 noise sweep, {runs} runs of 30 s (3000 steps) each, 2 worker processes")
    print(f"  cold start (build + compile on each worker, {4 * min(size, 64)} runs): {cold:.2f} s")
    print(f"  batched sweep, end to end:       {batched:8.2f} s  {rate:8.1f} runs/s")
    print(f"  plain Dask map of single runs:   {dask_map:8.2f} s  {dask_rate:8.1f} runs/s ({len(points)} runs)")
    print(f"  batched, this process (1 core):  {one_batch:8.2f} s  {local_rate:8.1f} runs/s ({len(local)} runs)")
    print(f"  one at a time, this process:     {one_at_a_time:8.2f} s  {single_rate:8.1f} runs/s ({singles} runs)")
    print(f"  CPU time of batched runs, this process: {1000 * batch_cpu / len(local):.2f} ms per run "
          "(the machine's load does not inflate it much)")
    print(f"  machine load (1-minute average) at the end: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"  where a batched run's CPU time goes (ms per run, one task of {local_runs} runs, this process):")
    for label, sec in phases.items():
        print(f"    {1000 * sec:7.3f}  {label}")
    print(f"  {runs} runs' CPU time alone, shared by 2 idle cores: {batch_cpu / len(local) * runs / 2:.2f} s (the rest "
          "of the end-to-end time: Dask tasks and transfers, the client's Parquet parts, summary and plots, and the "
          "machine's other load)")
    print(f"batched sweep on 2 workers (runs/s): ours {rate:.3g} vs plain Dask map of single runs {dask_rate:.3g} "
          f"= {rate / dask_rate:.2f}x")
    print(f"batched, one process (runs/s): ours {local_rate:.3g} vs one at a time {single_rate:.3g} "
          f"= {local_rate / single_rate:.2f}x")
    print(f"time for 1000 runs of 7.3 (s): ours {1000 / rate:.3g} vs target 10 = {1000 / rate / 10:.2f}x")


if __name__ == "__main__":
    main()
