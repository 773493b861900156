"""One run per folder (taichi_film.runs.lock): a live run's folder is refused to
--overwrite, --resume and a second run, naming its pid; a dead run's lock is taken
over with a warning; the lock goes on every way out."""
import json
import os
import socket
import subprocess
import sys

import pytest

from taichi_film.runs.lock import LOCK_NAME, RunLock, lock_owner
from taichi_film.runs.scene import main
from taichi_film.runs.settings import UsageError
from helpers import FLAGS, load, tiny


def write_lock(folder, pid, host=None):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / LOCK_NAME).write_text(json.dumps({"pid": pid, "host": host or socket.gethostname(), "started": 0}))


@pytest.fixture
def live_pid():
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    yield proc.pid
    proc.kill()
    proc.wait()


@pytest.fixture
def dead_pid():
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_the_lock_is_exclusive_and_released(tmp_path):
    with RunLock(tmp_path / "run") as lock:
        assert lock_owner(tmp_path / "run")["pid"] == os.getpid()
        with pytest.raises(UsageError, match=f"in use by a live run \\(pid {os.getpid()}"):
            RunLock(tmp_path / "run", "--overwrite").acquire()
    assert lock_owner(tmp_path / "run") is None and not lock.held


def test_a_live_runs_folder_is_refused_to_overwrite_and_resume(tmp_path, capsys, live_pid):
    scene = tiny(load("telephone_cord"))
    out = main(scene, FLAGS + ["--out", str(tmp_path / "run")])
    assert not (out / LOCK_NAME).exists()  # released after a finished run
    files = sorted(p.name for p in out.iterdir())
    write_lock(out, live_pid)
    for flag in ("--overwrite", "--resume"):
        with pytest.raises(SystemExit) as exit_:
            main(scene, FLAGS + ["--out", str(out), flag])
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and f"{flag}: " in err and f"pid {live_pid}" in err, err
        assert sorted(p.name for p in out.iterdir() if p.name != LOCK_NAME) == files  # nothing removed
    assert lock_owner(out)["pid"] == live_pid  # and its lock is left alone


def test_a_dead_runs_lock_is_taken_over_with_a_warning(tmp_path, capsys, dead_pid):
    scene = tiny(load("telephone_cord"))
    out = main(scene, FLAGS + ["--out", str(tmp_path / "run")])
    write_lock(out, dead_pid)
    main(scene, FLAGS + ["--out", str(out), "--overwrite"])
    err = capsys.readouterr().err
    assert f"took over the lock of process {dead_pid}, which is no longer running" in err
    assert not (out / LOCK_NAME).exists() and (out / "movie.mp4").exists()


def test_a_lock_from_another_host_is_refused_with_the_file_to_remove(tmp_path):
    write_lock(tmp_path / "run", 12345, host="elsewhere.example")
    with pytest.raises(UsageError, match=r"locked by pid 12345 on elsewhere.example.*remove .*\.lock"):
        RunLock(tmp_path / "run").acquire()
    (tmp_path / "run" / LOCK_NAME).write_text("garbage")
    with pytest.raises(UsageError, match="an unreadable lock"):
        RunLock(tmp_path / "run").acquire()


def test_a_refused_resume_releases_the_lock(tmp_path, capsys):
    scene = tiny(load("telephone_cord"))
    out = main(scene, FLAGS + ["--out", str(tmp_path / "run")])
    with pytest.raises(SystemExit):
        main(scene, FLAGS + ["--out", str(out), "--resume", "--eps", "0.07"])  # differs: refused
    assert "differs from these flags" in capsys.readouterr().err and not (out / LOCK_NAME).exists()


def test_overwrite_removes_only_what_params_json_lists(tmp_path, capsys):
    """The record lists the run's files ("writes"); --overwrite removes those and only
    those: a file the list leaves out is kept, a pattern out of the folder is ignored."""
    scene = tiny(load("telephone_cord"))
    out = main(scene, FLAGS + ["--out", str(tmp_path / "run")])
    record = json.loads((out / "params.json").read_text())
    assert "frames/frame_*.png" in record["writes"] and "metrics.csv" in record["writes"]
    record["writes"] = [w for w in record["writes"] if w != "metrics.csv"] + ["../outside.txt"]
    (out / "params.json").write_text(json.dumps(record))
    (tmp_path / "outside.txt").write_text("mine")
    (out / "metrics.csv").write_text("kept: not listed")
    main(scene, FLAGS + ["--out", str(out), "--overwrite"])
    assert "kept what the run did not write: metrics.csv" in capsys.readouterr().err
    assert (tmp_path / "outside.txt").read_text() == "mine"
