"""The products' parts here and in a spawned helper (:mod:`diphorm.core.pipeline._parts`):
results, errors that name their part, a helper that dies, parts taken back or waiting."""

from __future__ import annotations

import os
import time

import pytest

from diphorm.core.errors import InputError
from diphorm.core.pipeline._parts import PartRunner


def _where_am_i(tag: str) -> dict:
    return {tag: os.getpid()}


def _fails(name: str) -> dict:
    raise InputError(f"{name} cannot be written")


def _dies_in_a_helper(main_pid: int, tag: str) -> dict:
    """Ends the process at once (no exception, no clean-up) unless it is the main one."""
    if os.getpid() != main_pid:
        os._exit(3)
    return {tag: os.getpid()}


def _slow(seconds: float, tag: str) -> dict:
    time.sleep(seconds)
    return {tag: os.getpid()}


def _handed_to_the_helper(part, timeout_s: float = 30.0) -> None:
    """Wait until the feeder thread has handed ``part`` to the helper (a thread switch)."""
    end = time.monotonic() + timeout_s
    while part.where != "helper":
        assert time.monotonic() < end, f"{part.name} was never handed to the helper"
        time.sleep(0.01)


@pytest.mark.parametrize("processes", [1, 2])
def test_the_parts_results_are_merged_and_say_where_they_ran(processes):
    with PartRunner(processes) as runner:
        parts = [runner.submit(f"p{i}", _where_am_i, f"p{i}") for i in range(3)]
        if processes == 1:          # without a helper a part runs when it is submitted
            assert all(p.done.is_set() and p.where == "here" for p in parts)
        got = runner.finish()
        line = runner.timings()
    assert set(got) == {"p0", "p1", "p2"}
    for p in parts:
        assert (got[p.name] == os.getpid()) == (p.where == "here")
        assert p.where in ("here", "helper") and p.seconds >= 0
    if processes == 1:
        assert "helper" not in line
    else:
        assert "helper process" in line
    assert all(p.name in line for p in parts)


@pytest.mark.parametrize("processes", [1, 2])
def test_a_failing_part_raises_its_error_with_its_name_after_the_others(processes):
    with PartRunner(processes) as runner:
        runner.submit("map figure", _where_am_i, "a")
        runner.submit("rts figure", _fails, "the RTS figure")
        last = runner.submit("report", _where_am_i, "b")
        with pytest.raises(InputError, match="the RTS figure cannot be written") as err:
            runner.finish()
    assert err.value.product == "rts figure"
    assert last.done.is_set() and last.error is None     # the others were finished first


def test_the_parts_of_a_helper_that_died_run_here():
    main_pid = os.getpid()
    with PartRunner(2) as runner:
        first = runner.submit("dies", _dies_in_a_helper, main_pid, "a")
        _handed_to_the_helper(first)
        runner.submit("after", _dies_in_a_helper, main_pid, "b")
        got = runner.finish()
        later = runner.submit("later", _where_am_i, "c")     # no helper any more: here
    assert got == {"a": main_pid, "b": main_pid}
    assert first.where == "here" and later.where == "here" and later.result == {"c": main_pid}


def test_parts_the_helper_has_not_started_are_taken_back():
    """The helper is busy with a slow part: the two queued behind it run here."""
    with PartRunner(2) as runner:
        _handed_to_the_helper(runner.submit("slow", _slow, 1.5, "slow"))
        queued = [runner.submit(f"q{i}", _where_am_i, f"q{i}") for i in range(2)]
        got = runner.finish()
    assert [p.where for p in queued] == ["here", "here"]
    assert got["q0"] == got["q1"] == os.getpid() != got["slow"]


def test_an_error_here_leaves_the_queue_and_ends_the_helper():
    with pytest.raises(RuntimeError, match="boom"):
        with PartRunner(2) as runner:
            _handed_to_the_helper(runner.submit("slow", _slow, 0.5, "slow"))
            queued = runner.submit("never", _where_am_i, "never")
            raise RuntimeError("boom")
    assert not queued.done.is_set() and runner._pool is None


def test_a_helper_whose_parent_was_killed_ends():
    """The main process ends mid-part without any clean-up (os._exit, as a SIGKILL would):
    its helper does not wait for parts for ever, it ends within seconds."""
    import subprocess
    import sys

    script = (
        "import os, time\n"
        "from diphorm.core.pipeline._parts import PartRunner\n"
        "with PartRunner(2) as runner:\n"
        "    part = runner.submit('pid', os.getpid)\n"
        "    runner.finish()\n"
        "    print(part.result, flush=True)\n"
        "    runner.submit('slow', time.sleep, 60)\n"
        "    time.sleep(1.0)\n"
        "    os._exit(0)\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    helper = int(out.stdout.split()[0])
    assert helper != os.getpid()
    end = time.monotonic() + 20
    while _alive(helper):
        assert time.monotonic() < end, f"the helper {helper} outlived its parent"
        time.sleep(0.1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_export_refuses_fewer_than_one_process(week_site, capsys):
    from diphorm.core.cli import main

    assert main(["export", str(week_site), "--workers", "0"]) == 2
    assert "--workers must be ≥ 1, got 0" in capsys.readouterr().err


def _gathers(tag: str, inputs=None) -> dict:
    return {tag: sorted(inputs)}


@pytest.mark.parametrize("processes", [1, 2])
def test_a_part_after_others_takes_their_results_or_their_error(processes):
    with PartRunner(processes) as runner:
        firsts = [runner.submit(f"f{i}", _slow, 0.3, f"f{i}", figure=True) for i in range(2)]
        report = runner.submit("report", _gathers, "report", figure=True, after=firsts)
        got = runner.finish()
    assert got["report"] == ["f0", "f1"] and report.where in ("here", "helper")
    with PartRunner(processes) as runner:
        bad = runner.submit("figure", _fails, "the figure", figure=True)
        runner.submit("report", _gathers, "report", after=[bad])
        with pytest.raises(InputError, match="the figure cannot") as err:
            runner.finish()
    assert err.value.product == "figure"
