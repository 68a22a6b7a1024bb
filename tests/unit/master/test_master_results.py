"""Result: columns, atomic CSV/Parquet round trips, clear errors."""

import os
import stat

import numpy as np
import pandas as pd
import pytest

from cosim.simulate import Settings, simulate

from master_loops import kinematic_loop


@pytest.fixture(scope="module")
def result():
    return simulate(kinematic_loop(), Settings(stop_time=1.0, step=0.05))


def test_columns_are_time_then_block_variables(result):
    cols = list(result.frame.columns)
    assert cols[0] == "time" and "robot.x" in cols and "field.gx" in cols and "ctrl.omega_R" in cols
    np.testing.assert_allclose(result["time"], np.arange(21) * 0.05)
    np.testing.assert_allclose(result["field.gy"], -result["robot.y"])  # centerline: gy = -y
    with pytest.raises(KeyError, match="did you mean 'robot.x'"):
        result["robot.X"]


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_save_round_trip_leaves_no_temporary(result, tmp_path, suffix):
    path = result.save(tmp_path / "out" / f"run{suffix}")
    back = pd.read_csv(path) if suffix == ".csv" else pd.read_parquet(path)
    np.testing.assert_allclose(back.to_numpy(), result.frame.to_numpy(), rtol=1e-12)
    assert [p.name for p in path.parent.iterdir()] == [path.name]
    mask = os.umask(0o022)  # the file gets the umask's mode, not mkstemp's 0600
    try:
        again = result.save(tmp_path / f"again{suffix}")
    finally:
        os.umask(mask)
    assert stat.S_IMODE(again.stat().st_mode) == 0o644


def test_bad_settings_are_clear():
    with pytest.raises(ValueError, match="whole number of communication steps"):
        Settings(stop_time=1.0, step=0.3)
    with pytest.raises(ValueError, match="Extra inputs are not permitted"):
        Settings(stop_time=1.0, step=0.1, stepsize=2)
    with pytest.raises(ValueError, match="suffix"):
        simulate(kinematic_loop(), Settings(stop_time=0.1, step=0.05)).save("run.txt")
