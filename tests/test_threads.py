"""Independent parts of a job side by side (motorjax.threads)."""

import threading
import time

import pytest

from motorjax.threads import side_by_side


def test_results_come_in_the_items_order_and_run_side_by_side():
    """Two items that each wait for the other to start can only finish side by side."""
    started = threading.Barrier(2, timeout=10)

    def wait_for_the_other(x):
        started.wait()
        time.sleep(0.01 * (2 - x))          # the first item ends last
        return x * x
    assert side_by_side(wait_for_the_other, [1, 2], workers=2) == [1, 4]


def test_one_worker_runs_them_in_turn_in_the_calling_thread():
    seen = []
    assert side_by_side(lambda x: seen.append(threading.get_ident()) or -x, [1, 2, 3],
                        workers=1) == [-1, -2, -3]
    assert set(seen) == {threading.get_ident()}


def test_an_item_s_error_is_raised_to_the_caller():
    def fails_on_two(x):
        if x == 2:
            raise ValueError("item 2")
        return x
    with pytest.raises(ValueError, match="item 2"):
        side_by_side(fails_on_two, [1, 2, 3], workers=2)



def test_motorjax_threads_caps_the_threads_and_a_bad_value_is_a_clear_error(monkeypatch):
    """Under a pool of one process per core (Dask's workers) the parts run in turn."""
    from motorjax.scale_out import WORKER_ENV
    from motorjax.threads import THREADS_ENV, cores
    assert WORKER_ENV[THREADS_ENV] == "1"
    monkeypatch.setenv(THREADS_ENV, "3")
    assert cores() == 3
    for bad in ("0", "two", "-1"):
        monkeypatch.setenv(THREADS_ENV, bad)
        with pytest.raises(ValueError, match="MOTORJAX_THREADS"):
            cores()
