"""Helpers shared by the test modules."""
import os
import signal
import subprocess
import time

import pytest

from ppfctl.studies.sweep import HOLD_AFTER_ENV


def _kill_after_rows(cmd: list, out, held: int, stderr_path) -> str:
    """Run `cmd`, held by the sweep log's testing hook after `held` rows of
    ``out/results.csv``, kill its process group there and return the file's
    text: the kill lands mid-way however fast the machine is."""
    with open(stderr_path, "w") as fh:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=fh,
                                start_new_session=True,
                                env=os.environ | {HOLD_AFTER_ENV: str(held)})
    res = out / "results.csv"
    give_up = time.monotonic() + 600  # a guard against a hung run, not a timing assertion
    try:
        # the hook makes HELD rows the most the first process ever writes
        while not (res.exists() and res.read_text().count("\n") == 1 + held):
            assert proc.poll() is None, f"the run ended unheld: {stderr_path.read_text()}"
            assert time.monotonic() < give_up, f"not {held} rows in 10 minutes"
            time.sleep(0.05)
        assert proc.poll() is None
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    return res.read_text()


def _resume(cmd: list) -> None:
    """Run `cmd` again without the hold, to its end."""
    env = {k: v for k, v in os.environ.items() if k != HOLD_AFTER_ENV}
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)


@pytest.fixture
def kill_after_rows():
    """``kill_after_rows(cmd, out, held, stderr_path) -> results.csv text``."""
    return _kill_after_rows


@pytest.fixture
def resume():
    """``resume(cmd)``: the same command run again without the hold."""
    return _resume
