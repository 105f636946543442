"""Tests of boxpush.io.shipped: the sparse tables format is exact, records its identity, and is checked on
reading by value as `load_tables` checks a tables file, a crafted file refused in one line naming it."""


import numpy as np
import pytest

from boxpush import Config, train
from boxpush.io.archives import FileFormatError, read_npz, write_npz
from boxpush.io.logs import log_digest
from boxpush.io.shipped import FORMAT, config_digest, load_sparse, save_sparse

LOG = "ab" * 32
"""A log digest for tables that come from no shipped training."""


@pytest.fixture(scope="module")
def trained():
    c = Config(max_steps=120, sync_rounds=2)
    return {algo: train(algo, [0, 3], rounds=3, config=c).tables for algo in ("single", "team")}


def craft(path, out, edit_meta=None, edit_arrays=None):
    """`path` rewritten as `out` with its metadata or stored arrays edited and honest checksums."""
    meta, stored = read_npz(path, FORMAT, "sparse tables", newest=2)
    meta.pop("arrays")
    if edit_meta:
        edit_meta(meta)
    if edit_arrays:
        edit_arrays(stored)
    write_npz(out, stored, meta)
    return out


@pytest.mark.parametrize("algo", ["single", "team"])
def test_sparse_tables_read_back_bit_for_bit_and_smaller(trained, tmp_path, algo):
    """save_sparse then load_sparse gives every array to the bit (-0.0 too), in a file far smaller than dense."""
    tables = trained[algo]
    tables.arrays["q"].reshape(-1)[7] = -0.0
    path = save_sparse(tmp_path / "t.npz", tables, decision="t", log_sha256=LOG)
    back = load_sparse(path)
    assert back.algo == algo and back.seeds == tables.seeds and back.config == tables.config
    for name, a in tables.arrays.items():
        assert back.arrays[name].dtype == a.dtype and back.arrays[name].tobytes() == a.tobytes()
    assert path.stat().st_size < tables.arrays["q"].nbytes / 20
    again = save_sparse(tmp_path / "u.npz", tables, decision="t", log_sha256=LOG)
    assert again.read_bytes() == path.read_bytes()  # same bytes each time


def test_a_damaged_or_foreign_sparse_file_is_refused_with_its_name(trained, tmp_path):
    """A cut file, a plain tables file and positions past the table's end raise FileFormatError naming the file."""
    path = save_sparse(tmp_path / "t.npz", trained["team"], decision="t", log_sha256=LOG)
    cut = tmp_path / "cut.npz"
    cut.write_bytes(path.read_bytes()[:200])
    with pytest.raises(FileFormatError, match="cut.npz"):
        load_sparse(cut)
    from boxpush.io.files import save_tables

    save_tables(tmp_path / "dense.npz", trained["team"])
    with pytest.raises(FileFormatError, match="dense.npz"):
        load_sparse(tmp_path / "dense.npz")

    def past_the_end(stored):
        stored["q.steps"][-1] = np.uint32(2**31)

    with pytest.raises(FileFormatError, match="bad.npz.*out of range"):
        load_sparse(craft(path, tmp_path / "bad.npz", edit_arrays=past_the_end))


def test_a_file_records_its_identity_and_is_checked_against_what_the_reader_expects(trained, tmp_path):
    """The file records its identity; another label, learner, seeds, config or log than expected is refused by name."""
    tables = trained["team"]
    path = save_sparse(tmp_path / "R3.npz", tables, decision="R1", log_sha256=LOG)
    meta, _ = read_npz(path, FORMAT, "sparse tables", newest=2)
    assert (meta["decision"], meta["algo"], meta["log_sha256"]) == ("R1", "team", LOG)
    assert meta["config_sha256"] == config_digest(tables.config)
    back = load_sparse(path, decision="R1", algo="team", seeds=(0, 3), config=tables.config, log_sha256=LOG)
    assert back.arrays["q"].tobytes() == tables.arrays["q"].tobytes()
    wrong = {"decision": ("R3", "holds the tables of team 'R1', not of team 'R3'"),
             "algo": ("single", "holds the tables of team 'R1', not of single 'R1'"),
             "seeds": ((0, 1), r"holds seeds \[0, 3\], expected \[0, 1\]"),
             "config": (tables.config.replace(glie_exponent=0.5), r"another config .*glie_exponent"),
             "log_sha256": ("cd" * 32, "trained from another log")}
    for field, (value, message) in wrong.items():
        with pytest.raises(FileFormatError, match=f"R3.npz: .*{message}"):
            load_sparse(path, **{field: value})


def test_log_digest_tells_logs_apart_bit_for_bit():
    """Two training logs share a digest only when equal to the bit; a log of other dtypes has none."""
    log = train("single", [0], rounds=2, config=Config(max_steps=30)).log
    other = log.copy()
    other.loc[1, "return"] = np.nextafter(other.loc[1, "return"], np.inf)
    assert log_digest(log) == log_digest(log.copy()) != log_digest(other)
    with pytest.raises(ValueError, match="steps column is int64"):
        log_digest(log.astype({"steps": "float64"}))


def _tau_zero(stored):
    stored["tau"][0] = 0.0


def _visits_negative(stored):
    stored["visits"].reshape(-1)[5] = -1


CRAFTED = {
    "tau = 0": ("single", None, _tau_zero, "tau holds 0"),
    "negative visits": ("team", None, _visits_negative, r"visits holds a negative count \(-1\)"),
    "duplicated seeds": ("team", lambda m: m.update(seeds=[0, 0]), None, "repeat a seed"),
    "another algorithm in the config": ("team", lambda m: m["config"].update(algorithm="single"), None,
                                        "its config is for 'single' but its algo is 'team'"),
    "a config that is a number": ("team", lambda m: m.update(config=5), None, "no config in its metadata"),
    "sparse arrays that are a number": ("team", lambda m: m.update(sparse=5), None,
                                        "its list of sparse arrays is 5"),
    "a sparse array named by a list": ("team", lambda m: m["sparse"][0].update(name=["q"]), None,
                                       r"its list of sparse arrays"),
    "q both sparse and whole": ("single", None, lambda a: a.update(q=np.zeros((2, 3, 8192, 6))), "stored twice"),
    "q listed sparse twice": ("team", lambda m: m["sparse"].append(m["sparse"][0]), None, "stored twice"),
    "an algo that is a list": ("team", lambda m: m.update(algo=["team"]), None, r"algo \['team'\] is not one of"),
    "a config digest not its config's": ("team", lambda m: m.update(config_sha256="0" * 64), None,
                                         "its config digest 000000000000 is not that of its config"),
    "no decision": ("team", lambda m: m.pop("decision"), None, "it records no training"),
    "format version 1 (no identity)": ("team", lambda m: m.update(format_version=1), None,
                                       "format version 1 .it records no identity."),
}


@pytest.mark.parametrize("case", CRAFTED)
def test_a_crafted_file_is_refused_by_value_in_one_line_naming_it(trained, tmp_path, case):
    """A crafted value or malformed metadata (honest checksums) is one FileFormatError line naming it, no TypeError."""
    algo, edit_meta, edit_arrays, message = CRAFTED[case]
    path = save_sparse(tmp_path / "t.npz", trained[algo], decision="t", log_sha256=LOG)
    bad = craft(path, tmp_path / "crafted.npz", edit_meta, edit_arrays)
    with pytest.raises(FileFormatError, match=f"crafted.npz: .*{message}") as e:
        load_sparse(bad)
    assert "\n" not in str(e.value)


def test_save_sparse_refuses_an_identity_that_is_not_one(trained, tmp_path):
    """Shipped tables are written only with a training's label and a SHA-256 log digest."""
    with pytest.raises(ValueError, match="a training's label"):
        save_sparse(tmp_path / "t.npz", trained["team"], decision="", log_sha256=LOG)
    with pytest.raises(ValueError, match="SHA-256"):
        save_sparse(tmp_path / "t.npz", trained["team"], decision="R1", log_sha256="abc")
    assert not (tmp_path / "t.npz").exists()

