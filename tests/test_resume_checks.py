"""--resume verifies before it trusts: a newest checkpoint with a state no run could
have written, or a header without a key, falls back to the older one (and the resumed
run is still bitwise the straight run); counters beyond the frames and rows left on
disk fall back too, or are refused in one line when no checkpoint fits."""
import json
import shutil

import numpy as np
import pytest

from taichi_film.runs import checkpoint_files
from taichi_film.runs.scene import main
from helpers import FLAGS, load, tiny

RUN = FLAGS + ["--checkpoint-every", "3"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("straight") / "run"
    main(tiny(load("telephone_cord")), RUN + ["--out", str(out)])
    assert len(checkpoint_files(out)) == 2
    return out


def unfinished(finished, tmp_path):
    """A copy of the run with its final files gone: --resume goes on from a checkpoint."""
    out = tmp_path / "run"
    shutil.copytree(finished, out)
    for name in ("final_state.npz", "movie.mp4", "panels.png", "metrics.png"):
        (out / name).unlink()
    return out


def rewrite(path, change_header=None, **arrays_changed):
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    header = json.loads(str(arrays.pop("header")))
    if change_header:
        change_header(header)
    arrays.update(arrays_changed)
    with open(path, "wb") as f:
        np.savez(f, header=np.array(json.dumps(header)), **arrays)


def resume(out, capsys):
    main(tiny(load("telephone_cord")), RUN + ["--out", str(out), "--resume"])
    return capsys.readouterr().err


def same_final_state(a, b):
    x, y = np.load(a / "final_state.npz"), np.load(b / "final_state.npz")
    return all(np.array_equal(x[k], y[k]) for k in ("positions", "attached", "heights"))


def nan_u(path):
    with np.load(path) as d:
        u = d["u"].copy()
    u[3, 4, 0] = np.nan
    return u


def bad_status(path):
    with np.load(path) as d:
        s = d["status"].copy()
    s[0, 0] = 7
    return s


def lifted(path):
    with np.load(path) as d:
        u, s = d["u"].copy(), d["status"]
    u[..., 2][s == 1] = 0.5
    return u


@pytest.mark.parametrize("spoil, message", [
    (lambda p: rewrite(p, u=nan_u(p)), "state u holds 1 non-finite values"),
    (lambda p: rewrite(p, status=bad_status(p)), "status holds values other than 0, 1, 2"),
    (lambda p: rewrite(p, u=lifted(p)), "lifts attached nodes off the substrate"),
    (lambda p: rewrite(p, lambda h: h.pop("tau")), "lacks tau in its header"),
    (lambda p: rewrite(p, lambda h: h["extra"].pop("counters")), "lacks extra.counters"),
    (lambda p: rewrite(p, lambda h: h["extra"]["counters"].update(rows=True)), "invalid extra.counters.rows"),
])
def test_a_spoilt_newest_checkpoint_falls_back_to_the_older_one(finished, tmp_path, capsys, spoil, message):
    out = unfinished(finished, tmp_path)
    newest, older = checkpoint_files(out)[-1], checkpoint_files(out)[-2]
    spoil(newest)
    err = resume(out, capsys)
    assert message in err and "using an older checkpoint" in err and f"resuming from {older.name}" in err, err
    assert same_final_state(out, finished) and (out / "movie.mp4").exists()


def test_counters_beyond_the_files_on_disk_fall_back_or_are_refused(finished, tmp_path, capsys):
    out = unfinished(finished, tmp_path)
    older, newest = checkpoint_files(out)  # oldest first
    frames = sorted((out / "frames").glob("frame_*.png"))
    frames[-1].unlink()  # the newest checkpoint counted it; the older one did not
    err = resume(out, capsys)
    assert "frames in frames/, the folder holds" in err and f"resuming from {older.name}" in err, err
    assert same_final_state(out, finished) and len(list((out / "frames").glob("*.png"))) == len(frames)

    out = unfinished(finished, tmp_path / "rows")
    (out / "metrics.csv").unlink()  # every row is gone: no checkpoint can make them again
    files = sorted(p.name for p in out.rglob("*"))
    with pytest.raises(SystemExit) as exit_:
        resume(out, capsys)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "rows in metrics.csv, the folder holds 0" in err and "--overwrite" in err
    assert sorted(p.name for p in out.rglob("*")) == files  # nothing changed


def test_a_run_of_the_cohesive_law_resumes_from_its_checkpoint(tmp_path):
    """Under the cohesive law an attached node stands above z = 0 (its normal spring holds
    it): the resume check must read the checkpoint as the cohesive law's, not refuse it as
    a threshold state that lifts attached nodes; the resumed run ends bitwise the straight one."""
    scene = tiny(load("cohesive_cord"))
    straight = tmp_path / "straight"
    main(scene, RUN + ["--out", str(straight)])
    with np.load(checkpoint_files(straight)[0]) as data:
        assert "damage" in data.files and (data["u"][..., 2][data["status"] == 1] > 0).any()  # what is checked
    out = unfinished(straight, tmp_path)
    checkpoint_files(out)[-1].unlink()  # go on from the older one: steps are left to take
    main(scene, RUN + ["--out", str(out), "--resume"])
    with np.load(straight / "final_state.npz") as a, np.load(out / "final_state.npz") as b:
        for name in a.files:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)
