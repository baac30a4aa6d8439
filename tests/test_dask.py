"""``fix``/``check --scheduler``: the files as tasks of a Dask cluster (needs ``[dask]``).

Not skipped without dask: ``make test`` installs it (the ``test`` extra holds it).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import dask
import pytest
from distributed import Client, LocalCluster

from eulerfilter.bvh import JointSpec, format_bvh
from eulerfilter.cli import main
from eulerfilter.commands.batch import run_batch
from eulerfilter.commands.files import FileTask, _remove_leftovers, failure, fix_file

SPEC = [JointSpec("Hips", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition",
                                            "Zrotation", "Yrotation", "Xrotation"))]
DATA = Path(__file__).parent / "data" / "bvh"


def wrapped(offset: float) -> str:
    return format_bvh(SPEC, [[0, 0, 0, 170 + offset, 10, 0], [0, 0, 0, -175, 10, offset],
                             [0, 0, 0, -20, 170, -170]], 0.01, decimals=4)


@pytest.fixture(scope="module")
def client():
    with Client(processes=False, n_workers=2, threads_per_worker=1,
                dashboard_address=":0") as client:
        yield client


@pytest.fixture
def library(tmp_path):
    folder = tmp_path / "lib"
    (folder / "sub").mkdir(parents=True)
    for index in range(6):
        (folder / ("sub" if index % 2 else "") / f"take{index}.bvh").write_text(wrapped(index))
    for source in sorted(DATA.glob("*.bvh"))[:3]:
        (folder / source.name).write_bytes(source.read_bytes())
    (folder / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    return folder


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


def tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


@pytest.mark.slow
def test_fix_on_a_cluster_writes_the_bytes_of_jobs_1(capsys, client, library, tmp_path):
    code1, out1, err1 = run(capsys, "fix", library, "--out-dir", tmp_path / "one", "--json")
    code2, out2, err2 = run(capsys, "fix", library, "--out-dir", tmp_path / "dask", "--json",
                            "--scheduler", client.scheduler.address)
    assert (code1, code2) == (1, 1)  # the broken file, reported alike
    assert err1 == err2 and "broken.bvh" in err2
    one, other = tree(tmp_path / "one"), tree(tmp_path / "dask")
    assert len(one) == 9 and one == other
    strip = [{k: v for k, v in s.items() if k != "output"} for s in json.loads(out1)]
    assert strip == [{k: v for k, v in s.items() if k != "output"} for s in json.loads(out2)]


@pytest.mark.slow
def test_check_on_a_cluster_reports_as_jobs_2(capsys, client, library, tmp_path):
    code1, out1, err1 = run(capsys, "check", library, "--jobs", "2",
                            "--report", tmp_path / "a.json")
    code2, out2, err2 = run(capsys, "check", library, "--scheduler", client.scheduler.address,
                            "--report", tmp_path / "b.json")
    assert code1 == code2 == 3 and out1 == out2 and err1 == err2
    assert (tmp_path / "a.json").read_text() == (tmp_path / "b.json").read_text()


def test_an_unreachable_scheduler_is_one_error_line(capsys, library, monkeypatch):
    monkeypatch.setitem(dask.config.config, "distributed", {
        **dask.config.config["distributed"],
        "comm": {**dask.config.config["distributed"]["comm"], "timeouts": {"connect": "1s"}}})
    code, _, err = run(capsys, "check", library, "--scheduler", "tcp://127.0.0.1:9")
    assert code == 1 and "--scheduler tcp://127.0.0.1:9" in err
    assert len(err.strip().splitlines()) == 1


def test_a_scheduler_that_is_not_an_address_is_a_usage_error(capsys, library):
    code, _, err = run(capsys, "check", library, "--scheduler", "localhost")
    assert code == 2 and "tcp://HOST:PORT" in err


@pytest.fixture(scope="module")
def processes():
    """Two worker processes with nannies (they restart a killed worker).

    One task per worker at a time (``worker-saturation`` 1): a worker that dies takes only
    the task it runs, so only that task counts a failure; a task fails after two deaths.
    """
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}), \
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                         dashboard_address=":0") as cluster, Client(cluster) as client:
        yield client


@pytest.mark.slow
def test_a_killed_worker_does_not_stop_the_batch(processes, library, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    tasks = [FileTask(str(path), str(out / path.name)) for path in sorted(library.glob("*.bvh"))]
    marker = tmp_path / "killed-once"
    victim = tasks[1].source
    doomed = tasks[2].source

    def job(task):
        # The first attempt at the victim, and every attempt at the doomed file, leave a
        # temporary output behind, as a writer killed mid-file does, and kill the worker.
        if task.source == doomed or (task.source == victim and not marker.exists()):
            marker.touch()
            target = Path(task.target)
            temporary = target.parent / f".{target.name}.{os.getpid()}.0123abcd.eftmp"
            temporary.write_text("half a file")
            os._exit(9)
        return fix_file(task)

    results = run_batch(job, tasks, failure=failure, scheduler=processes,
                        cleanup=_remove_leftovers)
    expected = run_batch(fix_file, [FileTask(t.source, str(tmp_path / Path(t.target).name))
                                    for t in tasks], failure=failure)
    assert marker.exists()
    assert [r.failed for r in results] == [t.source in (doomed, str(library / "broken.bvh"))
                                           for t in tasks]
    assert "died" in results[2].message
    assert results[1].to_json()["wraps"] == expected[1].to_json()["wraps"]
    assert (out / Path(victim).name).read_bytes() == (tmp_path / Path(victim).name).read_bytes()
    assert not list(out.glob(".*.eftmp"))  # the killed workers' temporary files are gone
    assert not (out / Path(doomed).name).exists()


def test_run_batch_takes_a_client_and_keeps_input_order(client):
    results = run_batch(abs, [-3, "x", -1, -2], failure=lambda task, error: "bad",
                        scheduler=client)
    assert results == [3, "bad", 1, 2]


@pytest.mark.slow
def test_a_local_cluster_from_the_command_line(capsys, library, tmp_path):
    code1, _, err1 = run(capsys, "fix", library, "--out-dir", tmp_path / "one")
    code2, _, err2 = run(capsys, "fix", library, "--out-dir", tmp_path / "local",
                         "--scheduler", "local", "--jobs", "2")
    assert code1 == code2 == 1 and err1 == err2
    assert tree(tmp_path / "one") == tree(tmp_path / "local")


def test_without_dask_the_scheduler_is_one_line_with_the_install_command(capsys, library,
                                                                          monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    code, out, err = run(capsys, "check", library, "--scheduler", "local")
    assert code == 1 and out == ""
    assert err.strip().splitlines() == [
        "eulerfilter check: error: --scheduler local: --scheduler needs dask.distributed: "
        "pip install 'eulerfilter[dask]'"]


def test_results_stream_to_the_progress_bar(client):
    import io

    from eulerfilter.commands.batch import Progress

    stream = io.StringIO()
    bar = Progress(4, stream, enabled=True)
    run_batch(abs, [-1, -2, -3, -4], failure=lambda task, error: None, scheduler=client,
              progress=bar)
    assert bar.done == 4
    assert stream.getvalue().count("\r") == 4 and "4/4" in stream.getvalue()


@pytest.mark.slow
def test_relative_paths_on_a_cluster_get_a_warning(capsys, client, library, monkeypatch):
    monkeypatch.chdir(library.parent)
    code, _, err = run(capsys, "check", "lib/take0.bvh", "lib/take2.bvh", "--scheduler",
                       client.scheduler.address)
    assert code == 1  # the takes need a fix; checked all the same (the same folder here)
    [line] = [line for line in err.splitlines() if "warning" in line]
    assert "lib/take0.bvh and 1 more: a relative path is found by each worker" in line
