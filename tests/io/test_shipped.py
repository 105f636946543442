"""Tests of boxpush.io.shipped and boxpush.study.pretrained: the sparse tables format is exact, checked on
reading, and `pretrained` names what it can return."""


import numpy as np
import pytest

from boxpush import Config, train
from boxpush.io.archives import FileFormatError
from boxpush.io.shipped import load_sparse, save_sparse
from boxpush.study.pretrained import pretrained


@pytest.fixture(scope="module")
def trained():
    c = Config(max_steps=120, sync_rounds=2)
    return {algo: train(algo, [0, 3], rounds=3, config=c).tables for algo in ("single", "team")}


@pytest.mark.parametrize("algo", ["single", "team"])
def test_sparse_tables_read_back_bit_for_bit_and_smaller(trained, tmp_path, algo):
    """save_sparse then load_sparse gives the same arrays to the bit (negative zeros too),
    config and seeds, in a file much smaller than the dense tables."""
    tables = trained[algo]
    tables.arrays["q"].reshape(-1)[7] = -0.0
    path = save_sparse(tmp_path / "t.npz", tables)
    back = load_sparse(path)
    assert back.algo == algo and back.seeds == tables.seeds and back.config == tables.config
    for name, a in tables.arrays.items():
        assert back.arrays[name].dtype == a.dtype and back.arrays[name].tobytes() == a.tobytes()
    assert path.stat().st_size < tables.arrays["q"].nbytes / 20
    assert save_sparse(tmp_path / "u.npz", tables).read_bytes() == path.read_bytes()  # same bytes each time


def test_a_damaged_or_foreign_sparse_file_is_refused_with_its_name(trained, tmp_path):
    """A cut file, a plain tables file and a file whose positions run past the table each raise
    FileFormatError naming the file; nothing is returned."""
    path = save_sparse(tmp_path / "t.npz", trained["team"])
    cut = tmp_path / "cut.npz"
    cut.write_bytes(path.read_bytes()[:200])
    with pytest.raises(FileFormatError, match="cut.npz"):
        load_sparse(cut)
    from boxpush.io.files import save_tables

    save_tables(tmp_path / "dense.npz", trained["team"])
    with pytest.raises(FileFormatError, match="dense.npz"):
        load_sparse(tmp_path / "dense.npz")
    # positions past the table's end, in an otherwise valid file (checksums and all)
    import json

    from boxpush.io.archives import write_npz

    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files if k != "metadata"}
        meta = json.loads(str(z["metadata"]))
    arrays["q.steps"][-1] = np.uint32(2**31)
    bad = tmp_path / "bad.npz"
    write_npz(bad, arrays, {k: v for k, v in meta.items() if k not in ("arrays",)})
    with pytest.raises(FileFormatError, match="bad.npz.*out of range"):
        load_sparse(bad)


def test_pretrained_names_the_trainings_it_knows_and_the_missing_file(tmp_path):
    """An unknown decision is refused with the list of known ones; a known one whose file is not
    there raises FileFormatError naming the path; a present one is read."""
    with pytest.raises(ValueError, match="R3"):
        pretrained("team", "R9", folder=tmp_path)
    with pytest.raises(FileFormatError, match="R3.npz"):
        pretrained("team", "R3", folder=tmp_path)
    c = Config(max_steps=60, sync_rounds=2)
    save_sparse(tmp_path / "single.npz", train("single", [1], rounds=1, config=c).tables)
    assert pretrained("single", folder=tmp_path).seeds == (1,)


def test_the_shipped_tables_are_those_of_the_confirmatory_trainings():
    """Every file in data/pretrained holds the paper-scale tables of the training its name
    labels (algorithm, seeds, config with its rounds), and the co-primary baselines are there."""
    from boxpush.io.shipped import PRETRAINED_DIR
    from boxpush.study import confirmatory

    files = sorted(PRETRAINED_DIR.glob("*.npz"))
    assert {"single", "R1", "R2", "R3"} <= {f.stem for f in files}
    for f in files:
        job = confirmatory.training_job(f.stem.replace("-", " "))
        tables = load_sparse(f)
        assert (tables.algo, tables.seeds) == (job.algo, job.seeds)
        assert tables.config == job.config().replace(rounds=job.rounds)
    assert pretrained("team").config.glie_power == 1 / 3 and pretrained("team", "R3").config.team_exploration == "team"
