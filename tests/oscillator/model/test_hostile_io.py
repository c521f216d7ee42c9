"""Model files are untrusted input (issue 13, "Files and paths" and the exit-code contract):
oscillator.model.io (with the naming of ModalSystem / ModalContact errors) and ``frf --model``.

Every test here is a regression test of one reproducer of issue 13, plus Hypothesis over
random and mutated JSON and CSV model files: the loader returns a ModalSystem or raises
FrictionInputError (nothing else, a bounded message that quotes at most a 40-character excerpt
of the file), and ``frictionfmu frf --model FILE --json`` exits 2 with one JSON object
``{"error": ...}`` for every file it rejects (0 for the others, or 1 with ``"success": false`` when
the solver reports that it did not converge on a model that loaded).
"""

import contextlib
import io
import json
import math
import os
import re
import sys

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from contact import FrictionInputError
from oscillator.cli import main
from oscillator.model import ModalSystem, load_modal_model, model_from_dict
from oscillator.model.io import (EXCERPT_CHARS, MAX_CSV_BYTES, MAX_JSON_BYTES, MAX_JSON_DEPTH, excerpt,
                                 read_limited)

TABLE1 = {
    "freq_hz": [0.9, 1.1], "damping_ratio": [0.02, 0.02], "mass": [1.0, 1.0],
    "force_amplitude": [1.0, 1.0], "force_phase_deg": [0.0, 0.0],
    "contacts": [{"name": "c", "mode_shape": [[1.0, 1.0], [1.0, -1.0]], "k": 20.0, "mu": 0.5,
                  "normal_load": 2.0}],
}
CSV_MODEL = {"modes": "modes.csv",
             "contacts": [{"name": "c", "k": [[20.0, 5.0], [5.0, 10.0]], "mu": 0.5, "normal_load": 2.0}]}
MODES_CSV = ("# two modes\nfreq_hz,damping_ratio,mass,force_amplitude,force_phase_deg,c.x,c.y\n"
             "0.9,0.02,1.0,1.0,0.0,1.0,1.0\n1.1,0.02,1.0,1.0,0.0,1.0,-1.0\n")
PASSWD = "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n"
#: a secret longer than an excerpt: no error message may contain more than EXCERPT_CHARS of it
SECRET = "S3CRET-" * 20
FRF = ("--fmin", "1.2", "--fmax", "1.25", "--step", "0.05", "--harmonics", "1", "--samples", "16", "--json")
posix = pytest.mark.skipif(sys.platform == "win32", reason="FIFOs and /dev are POSIX")


def _model(folder, d=TABLE1, name="m.json", csv=None):
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / name
    if isinstance(d, bytes):
        p.write_bytes(d)
    else:
        p.write_text(d if isinstance(d, str) else json.dumps(d))
    if csv is not None:
        (folder / "modes.csv").write_bytes(csv if isinstance(csv, bytes) else csv.encode())
    return p


def _with(d, **fields):
    d = json.loads(json.dumps(d))
    for k, v in fields.items():
        if k.startswith("c_"):
            d["contacts"][0][k[2:]] = v
        else:
            d[k] = v
    return d


def _check_message(exc):
    msg = str(exc)
    assert SECRET[:EXCERPT_CHARS + 1] not in msg, msg
    assert "root:x" not in msg and "daemon:" not in msg, msg
    assert all(ch.isprintable() or ch == "\n" for ch in msg), msg  # ("\n": numpy's 2x2 matrices)
    assert len(msg) < 700, msg
    return msg


def _raises(path, match, **kw):
    with pytest.raises(FrictionInputError, match=match) as ei:
        load_modal_model(path, **kw)
    return _check_message(ei.value)


def _cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(argv))
    return rc, out.getvalue(), err.getvalue()


def _cli_rejects(path, match):
    rc, out, err = _cli("frf", "--model", str(path), *FRF)
    assert rc == 2, (out, err)
    d = json.loads(out)  # exactly one JSON object
    assert set(d) == {"error"} and "Traceback" not in err
    assert re.search(match, d["error"]), d["error"]
    _check_message(d["error"])


# ------------------------------------------------------------- referenced files (paths)
@pytest.mark.parametrize("ref", ["../../../../../../etc/passwd", "/etc/passwd", "sub/../../outside.csv"])
def test_modes_outside_the_folder_is_rejected_without_reading(tmp_path, ref):
    (tmp_path / "outside.csv").write_text(PASSWD)
    p = _model(tmp_path / "model", _with(CSV_MODEL, modes=ref))
    _raises(p, r"`modes` must (name a file inside|be a path relative to) the model file's folder")
    _cli_rejects(p, r"`modes`")


def test_modes_symlink_out_of_the_folder(tmp_path):
    (tmp_path / "outside.csv").write_text(MODES_CSV)
    folder = tmp_path / "model"
    p = _model(folder, CSV_MODEL)
    os.symlink(tmp_path / "outside.csv", folder / "modes.csv")
    _raises(p, r"leads outside it \(`\.\.` or a symbolic link\)")
    # a link that stays inside the folder is fine
    (folder / "modes.csv").unlink()
    (folder / "real.csv").write_text(MODES_CSV)
    os.symlink(folder / "real.csv", folder / "modes.csv")
    assert load_modal_model(p).n_modes == 2


def test_allowed_dirs(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    (shared / "modes.csv").write_text(MODES_CSV)
    rel = _model(tmp_path / "model", _with(CSV_MODEL, modes="../shared/modes.csv"), "rel.json")
    ab = _model(tmp_path / "model", _with(CSV_MODEL, modes=str(shared / "modes.csv")), "abs.json")
    _raises(rel, "leads outside it")
    _raises(ab, "got the absolute path")
    for p in (rel, ab):
        assert load_modal_model(p, allowed_dirs=[shared]).n_modes == 2
        assert ModalSystem.from_file(p, allowed_dirs=[str(shared)]).n_modes == 2
    _raises(ab, r"\(or `allowed_dirs`\)", allowed_dirs=[tmp_path / "model"])
    d = _with(CSV_MODEL, modes="../shared/modes.csv")
    assert model_from_dict(d, str(tmp_path / "model"), allowed_dirs=[shared]).n_modes == 2


@posix
@pytest.mark.timeout(60)
def test_fifo_device_and_directory_never_block(tmp_path):
    folder = tmp_path / "model"
    p = _model(folder, CSV_MODEL)
    os.mkfifo(folder / "modes.csv")  # nobody writes: an open without O_NONBLOCK would block forever
    _raises(p, r"`modes` must be a regular file, got a FIFO")
    (folder / "modes.csv").unlink()
    (folder / "modes.csv").mkdir()
    _raises(p, r"`modes` must be a regular file, got a directory")
    # the model file itself
    os.mkfifo(folder / "fifo.json")
    _raises(folder / "fifo.json", r"`model` must be a regular file, got a FIFO")
    _cli_rejects(folder / "fifo.json", r"got a FIFO")
    _raises("/dev/zero", r"`model` must be a regular file, got a device")
    _raises(folder, r"`model` must be a regular file, got a directory")
    # a link to /dev/zero inside an allowed folder is still a device
    zfolder = tmp_path / "z"
    pz = _model(zfolder, CSV_MODEL)
    os.symlink("/dev/zero", zfolder / "modes.csv")
    _raises(pz, r"got a device", allowed_dirs=["/dev"])
    _raises(_model(zfolder, _with(CSV_MODEL, modes="/dev/zero"), "abs.json"), r"got a device",
            allowed_dirs=["/dev"])


def test_size_limits(tmp_path):
    folder = tmp_path / "model"
    p = _model(folder, CSV_MODEL)
    with open(folder / "modes.csv", "wb") as fh:  # sparse: costs no disk
        fh.truncate(MAX_CSV_BYTES + 1)
    _raises(p, rf"`modes` file .* must be at most {MAX_CSV_BYTES} bytes, got {MAX_CSV_BYTES + 1}")
    big = folder / "big.json"
    with open(big, "wb") as fh:
        fh.truncate(MAX_JSON_BYTES + 1)
    _raises(big, rf"`model` file .* must be at most {MAX_JSON_BYTES} bytes")
    # read_limited itself: exactly the limit is fine
    f = folder / "ten"
    f.write_bytes(b"0123456789")
    assert read_limited(str(f), "x", 10) == b"0123456789"
    with pytest.raises(FrictionInputError, match=r"`x` file .* must be at most 9 bytes, got 10"):
        read_limited(str(f), "x", 9)
    with pytest.raises(FrictionInputError, match=r"`x` file .* could not be read"):
        read_limited(str(folder / "missing"), "x", 9)
    with pytest.raises(FrictionInputError, match=r"without NUL"):
        read_limited("a\x00b", "x", 9)
    _raises(_model(folder, _with(CSV_MODEL, modes="a\x00b"), "nul.json"), r"`modes` must be the path of a file")
    _raises(_model(folder, _with(CSV_MODEL, modes=""), "empty.json"), r"`modes` must be the path of a file")


# ------------------------------------------------------------- content is quoted as an excerpt only
def test_csv_content_is_never_echoed(tmp_path):
    # a passwd-like table inside the folder: its header names no known column
    folder = tmp_path / "model"
    p = _model(folder, CSV_MODEL, csv=PASSWD)
    _raises(p, r"`freq_hz` is missing from the modal data")  # _check_message: no "root:x"
    # a cell of a known column: an escaped excerpt of at most EXCERPT_CHARS characters
    bad = "\x1b[31m" + SECRET + "\n"
    p = _model(folder, CSV_MODEL, csv=MODES_CSV.replace("0.9,0.02", f'"{bad}",0.02'))
    msg = _raises(p, r"`freq_hz` \(CSV row 2\) must be a number, got '\\x1b\[31mS3CRET")
    assert msg.endswith("...")
    # a contact column names the contact's field
    p = _model(folder, CSV_MODEL, csv=MODES_CSV.replace("1.0,-1.0", "1.0,minus one"))
    _raises(p, r"`contacts\[0\]\.mode_shape` \(CSV column 'c\.y', row 3\) must be a number, got 'minus one'")
    # duplicate and ragged rows
    _raises(_model(folder, CSV_MODEL, csv="freq_hz,freq_hz\n1,1\n"), r"header has the column 'freq_hz' twice")
    _raises(_model(folder, CSV_MODEL, csv=MODES_CSV + "1,2\n"), r"`modes` CSV row 4 has 2 values")
    _raises(_model(folder, CSV_MODEL, csv="freq_hz\n" + "x" * 200000 + "\n"), r"not a valid CSV table")


@pytest.mark.parametrize("field,value,match", [
    ("c_mu", SECRET, r"`contacts\[0\]\.mu` must be a number, got 'S3CRET"),
    ("c_mu", [SECRET], r"`contacts\[0\]\.mu` must be a number"),
    ("c_mu", {"a": SECRET}, r"`contacts\[0\]\.mu` must be a number"),
    ("c_substeps", SECRET, r"`contacts\[0\]\.substeps` must be a number"),
    ("c_k", SECRET, r"`contacts\[0\]\.k` must be a number or a 2x2 list"),
    ("c_k", [[SECRET, 1], [1, 2]], r"`contacts\[0\]\.k`"),
    ("c_normal_load", SECRET, r"`contacts\[0\]\.normal_load` must be a number >= 0, 'stuck' or harmonics"),
    ("c_normal_load", {"mean": SECRET}, r"`contacts\[0\]\.normal_load\.mean` must be a number"),
    ("c_normal_load", {"mean": 1.0, SECRET: 1}, r"`contacts\[0\]\.normal_load` has unknown key"),
    ("c_normal_load", {"mean": 1.0, "harmonics": [[SECRET, 0]]}, r"`contacts\[0\]\.normal_load\.harmonics`"),
    ("c_mode_shape", SECRET, r"`contacts\[0\]\.mode_shape` must be an \(N, 2\)"),
    ("c_name", SECRET * 3, None),
    ("c_" + SECRET, 1.0, r"is not a contact field"),
    (SECRET, 1.0, r"is not a field of the model format"),
    ("\x1b[2J", 1.0, r"`'\\x1b\[2J'` is not a field"),
    ("freq_hz", [SECRET, 1.0], r"`freq_hz` must be a list of real numbers"),
    ("modes", [SECRET], r"`modes` must be the path of a CSV file"),
], ids=lambda v: (v if isinstance(v, str) else repr(v))[:24])
def test_json_content_is_quoted_as_an_excerpt(tmp_path, field, value, match):
    d = _with(TABLE1, **{field: value})
    if field == "c_name":  # a long name is fine, but quoted short in later errors
        d["contacts"][0]["mu"] = -1.0
        match = r"`contacts\[0\]\.mu` must be >= 0, got -1\.0"
    _raises(_model(tmp_path, d), match)


def test_excerpt():
    assert excerpt("abc") == "'abc'"
    assert excerpt("a" * 50) == repr("a" * EXCERPT_CHARS) + "..."
    assert excerpt("\x1b\n") == r"'\x1b\n'"
    assert excerpt([1, 2]) == "[1, 2]"
    assert excerpt(["\x1b" * 30]) == repr(["\x1b" * 30])[:EXCERPT_CHARS] + "..."


# ------------------------------------------------------------- the exit-code items of issue 13
def _cases(tmp_path):
    deep = "[" * 100000 + "]" * 100000
    nested = json.dumps(_with(TABLE1, description=json.loads("[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1))))
    return {
        "invalid UTF-8 JSON": (_model(tmp_path / "a", b'{"freq_hz": [0.9, 1.1], "description": "\xff\xfe"}'),
                               r"`model` file .* must be UTF-8 text: byte 40 \(invalid start byte\)"),
        "invalid UTF-8 CSV": (_model(tmp_path / "b", CSV_MODEL, csv=MODES_CSV.encode() + b"\xc3(\n"),
                              r"`modes` file .* must be UTF-8 text"),
        "deep JSON (RecursionError)": (_model(tmp_path / "c", deep), rf"deeper than {MAX_JSON_DEPTH} levels"),
        "nested beyond the limit": (_model(tmp_path / "d", nested), rf"deeper than {MAX_JSON_DEPTH} levels"),
        "ragged mode_shape": (_model(tmp_path / "e", _with(TABLE1, c_mode_shape=[[1.0, 1.0], [1.0]])),
                              r"`contacts\[0\]\.mode_shape` must be an \(N, 2\) or \(N, 3\) list"),
        "ragged freq_hz": (_model(tmp_path / "f", _with(TABLE1, freq_hz=[[0.9], 1.1])), r"`freq_hz` must be"),
        "ragged normal_load": (_model(tmp_path / "g", _with(TABLE1, c_normal_load=[1.0, [1.0, 2.0]])),
                               r"`contacts\[0\]\.normal_load` harmonics must be a flat list"),
        "ragged harmonics": (_model(tmp_path / "h", _with(TABLE1, c_normal_load={"mean": 1,
                                                                                 "harmonics": [[1, 2], [1]]})),
                             r"`contacts\[0\]\.normal_load\.harmonics` must be a list of \[re, im\] pairs"),
        "non-numeric JSON": (_model(tmp_path / "i", _with(TABLE1, damping_ratio=[0.02, {}])),
                             r"`damping_ratio` must be"),
        "not JSON": (_model(tmp_path / "j", '{"freq_hz": [0.9,'), r"is not valid JSON: .* \(line 1, column 18\)"),
        "top level not an object": (_model(tmp_path / "k", "[1, 2]"), r"must be a JSON object, got list"),
        "NaN freq_hz (CSV)": (_model(tmp_path / "l", CSV_MODEL, csv=MODES_CSV.replace("0.9,", "nan,")),
                              r"`freq_hz` must be finite, got nan at index \(0,\)"),
        "inf mode shape (CSV)": (_model(tmp_path / "m", CSV_MODEL, csv=MODES_CSV.replace("1.0,-1.0", "1.0,-inf")),
                                 r"`contacts\[0\]\.mode_shape` must be finite, got -inf at index \(1, 1\)"),
        "NaN mu": (_model(tmp_path / "n", _with(TABLE1, c_mu=float("nan"))), r"`contacts\[0\]\.mu` must be finite"),
        "inf k": (_model(tmp_path / "o", _with(TABLE1, c_k=float("inf"))), r"`contacts\[0\]\.k` must be finite"),
        "NaN mode shape": (_model(tmp_path / "p", _with(TABLE1, c_mode_shape=[[1, float("nan")], [1, 1]])),
                           r"`contacts\[0\]\.mode_shape` must be finite, got nan at index \(0, 1\)"),
        "NaN normal load": (_model(tmp_path / "q", _with(TABLE1, c_normal_load=float("nan"))),
                            r"`contacts\[0\]\.normal_load` must be finite"),
        "huge integer": (_model(tmp_path / "r", json.dumps(TABLE1).replace("[0.9,", "[" + "9" * 400 + ",")),
                         r"`freq_hz` must be finite, got inf at index \(0,\)"),
        "integer beyond int's digit limit": (_model(tmp_path / "s", json.dumps(TABLE1).replace(
                                                 '"mu": 0.5', '"mu": ' + "9" * 5000)),
                                             r"`contacts\[0\]\.mu` must be finite, got inf"),
    }


@pytest.mark.parametrize("case", [
    "invalid UTF-8 JSON", "invalid UTF-8 CSV", "deep JSON (RecursionError)", "nested beyond the limit",
    "ragged mode_shape", "ragged freq_hz", "ragged normal_load", "ragged harmonics", "non-numeric JSON",
    "not JSON", "top level not an object", "NaN freq_hz (CSV)", "inf mode shape (CSV)", "NaN mu", "inf k",
    "NaN mode shape", "NaN normal load", "huge integer", "integer beyond int's digit limit"])
def test_bad_model_files_exit_2_with_one_json_object(tmp_path, case):
    path, match = _cases(tmp_path)[case]
    _raises(path, match)
    _cli_rejects(path, match)


def test_utf8_bom_and_stuck_infinity_are_accepted(tmp_path):
    s = load_modal_model(_model(tmp_path, b"\xef\xbb\xbf" + json.dumps(TABLE1).encode()))
    assert s.n_modes == 2
    s = load_modal_model(_model(tmp_path, json.dumps(_with(TABLE1, c_normal_load=float("inf")))))
    assert s.contacts[0].stuck  # JSON Infinity is the stuck limit, where inf is allowed


# ------------------------------------------------------------- derived quantities that overflow
@pytest.mark.parametrize("fields,match", [
    ({"freq_hz": [1e308, 1.1]}, r"`freq_hz` must be <= 1\.592e\+149 \(mode 0\) so that the modal stiffness"),
    ({"freq_hz": [1e200, 1.1]}, r"`freq_hz` must be <= "),
    ({"mass": [1e299, 1.0], "freq_hz": [10.0, 1.1]}, r"`mass` must be <= 2\.533e\+296 \(mode 0\)"),
    ({"mass": [1e-301, 1.0]}, r"`mass` must be >= 1e-300"),
    # a subnormal frequency: the static modal stiffness underflowed to 0 (ZeroDivisionError in the MHB)
    ({"freq_hz": [1e-320, 1.1]},
     r"`freq_hz` must be >= 1\.592e-151 \(mode 0\) so that the modal stiffness .* >= 1e-300"),
    ({"damping_ratio": [1e300, 0.02]}, r"`damping_ratio` must be <= 8\.842e\+298 \(mode 0\) so that the modal damping"),
    ({"force_amplitude": [1e308, 1.0]}, r"`force_amplitude` must be <= 1e\+300, got 1e\+308 \(mode 0\)"),
    ({"c_mode_shape": [[1e200, 1.0], [1.0, -1.0]]}, r"`contacts\[0\]\.mode_shape` is too large: the stuck contact "
                                                   r"stiffness .* of mode 0 \(about 10\^401 N/m\)"),
    ({"c_k": [[1e300, 0.0], [0.0, 1e300]], "c_mode_shape": [[2.0, 1.0], [1.0, -1.0]]},
     r"`contacts\[0\]\.k` is too large"),
])
def test_overflowing_derived_quantities_name_the_users_field(tmp_path, fields, match):
    """Issue 13: `freq_hz` 1e308 reported "`z` must be finite", an internal name."""
    p = _model(tmp_path, _with(TABLE1, **fields))
    msg = _raises(p, match)
    assert "`z`" not in msg
    rc, out, err = _cli("frf", "--model", str(p), *FRF)
    assert rc == 2 and json.loads(out)["error"] == msg and "Warning" not in err


def test_bounds_are_inclusive():
    # the largest accepted values still build a system (the bound of the message is the rule)
    ModalSystem(mass=[1.0], freq_hz=[1.5e149], damping_ratio=[0.0], mode_shape=[1.0, 0.0], force_amplitude=[1e300])
    ModalSystem(mass=[1e-300], freq_hz=[1.0], damping_ratio=[0.02], mode_shape=[1.0, 0.0], force_amplitude=[1.0])


# ------------------------------------------------------------- Hypothesis over model files
_LEAF = st.one_of(
    st.none(), st.booleans(), st.integers(-10**20, 10**20), st.sampled_from([10**400, -10**400, 0, 1, -1]),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=20),
    st.sampled_from([SECRET, "stuck", "inf", "nan", "../../etc/passwd", "/dev/zero", "/etc/passwd",
                     "modes.csv", "\x1b[31m", "1e308", "c.x", "freq_hz"]))
_VALUE = st.recursive(_LEAF, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(st.sampled_from(["mean", "harmonics", "name", "k", SECRET, "x"]), inner,
                                        max_size=3), max_leaves=10)


def _paths(v, prefix=()):
    yield prefix
    if isinstance(v, dict):
        for k, x in v.items():
            yield from _paths(x, prefix + (k,))
    elif isinstance(v, list):
        for i, x in enumerate(v):
            yield from _paths(x, prefix + (i,))


#: numbers of any magnitude (the loader), and moderate ones (the CLI runs the solver on what loads)
_ANY_NUMBER = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, 1e-320, 1e308, 1e150]))
_MODERATE = st.one_of(st.floats(-1e3, 1e3), st.floats(1e-3, 1e3), st.sampled_from([0.0, 1.0, 2.0]))


@st.composite
def _documents(draw, numbers):
    """A model (inline or with a CSV table) with a few fields replaced, deleted or added, or numbers changed."""
    d = json.loads(json.dumps(draw(st.sampled_from([TABLE1, CSV_MODEL]))))
    for _ in range(draw(st.integers(0, 3))):
        paths = list(_paths(d))[1:]
        if not paths:
            break
        op = draw(st.sampled_from(["number", "number", "replace", "replace", "delete", "add"]))
        if op == "number":
            paths = [q for q in paths if isinstance(_get(d, q), float)] or paths
        path = draw(st.sampled_from(paths))
        parent = _get(d, path[:-1])
        if op == "number":
            parent[path[-1]] = draw(numbers)
        elif op == "replace":
            parent[path[-1]] = draw(_VALUE)
        elif op == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.sampled_from(["mass", "modes", "kn", "n0", "substeps", "k", SECRET]))] = draw(_VALUE)
        else:
            parent.append(draw(_VALUE))
    return d


def _get(d, path):
    for key in path:
        d = d[key]
    return d


def _mutate_bytes(draw, data: bytes) -> bytes:
    """Truncate, flip or insert bytes (invalid UTF-8 included), or nest the whole document."""
    op = draw(st.sampled_from(["none", "none", "truncate", "flip", "insert", "nest"]))
    if op == "truncate" and data:
        return data[:draw(st.integers(0, len(data) - 1))]
    if op == "flip" and data:
        i = draw(st.integers(0, len(data) - 1))
        return data[:i] + bytes([data[i] ^ draw(st.integers(1, 255))]) + data[i + 1:]
    if op == "insert":
        i = draw(st.integers(0, len(data)))
        junk = draw(st.sampled_from([b"\xff", b"\x00", b"\xc3", b"[", b"{", b",", b'"', b"\n", b"#", b"NaN", b"1e999"]))
        return data[:i] + junk + data[i:]
    if op == "nest":
        n = draw(st.integers(MAX_JSON_DEPTH - 2, 3 * MAX_JSON_DEPTH))
        return b"[" * n + data + b"]" * n
    return data


@st.composite
def _files(draw, numbers=_ANY_NUMBER):
    doc = draw(_documents(numbers))
    text = json.dumps(doc).encode()
    csv = MODES_CSV.encode()
    if draw(st.booleans()):
        text = _mutate_bytes(draw, text)
    else:  # the CSV table: a cell replaced, then bytes mutated
        rows = [r.split(",") for r in MODES_CSV.splitlines()]
        i = draw(st.integers(1, len(rows) - 1))
        j = draw(st.integers(0, len(rows[i]) - 1))
        rows[i][j] = draw(st.sampled_from(["nan", "inf", "-1", "0", "1e308", "1e-320", "", " ", SECRET, "x",
                                           '"1,2"', "1;2", "0x10", "1_0", "\x1b[0m"]))
        csv = _mutate_bytes(draw, "\n".join(",".join(r) for r in rows).encode())
    return text, csv


def _write_case(folder, text, csv):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "m.json").write_bytes(text)
    (folder / "modes.csv").write_bytes(csv)
    return folder / "m.json"


_SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@settings(max_examples=300, **_SETTINGS)
@given(case=_files())
def test_loader_returns_a_system_or_raises_friction_input_error(tmp_path, case):
    p = _write_case(tmp_path / "h", *case)
    try:
        s = load_modal_model(p)
    except FrictionInputError as exc:
        event("rejected")
        _check_message(exc)
    else:
        event("loaded")
        assert isinstance(s, ModalSystem) and s.contacts and s.n_modes >= 1


@settings(max_examples=60, **_SETTINGS)
@given(case=_files(_MODERATE))
def test_frf_model_exits_2_for_bad_files_with_one_json_object(tmp_path, case):
    p = _write_case(tmp_path / "c", *case)
    rc, out, err = _cli("frf", "--model", str(p), *FRF)
    event(f"exit {rc}")
    assert rc in (0, 1, 2), (rc, out, err)
    d = json.loads(out)  # exactly one JSON object (json.loads rejects trailing data)
    assert isinstance(d, dict) and "Traceback" not in err
    if rc == 2:  # a bad model file
        assert set(d) == {"error"}
        _check_message(d["error"])
    else:  # it loaded: 0, or 1 only for a solver that reports it did not converge (the CLI contract)
        assert d["curves"] and d["success"] is (rc == 0), (rc, out, err)


# ------------------------------------------------------------- issue 19
@pytest.mark.parametrize("z", [1e200, -1e200, 1e160])
def test_a_huge_normal_mode_shape_is_one_clear_error_without_warnings(tmp_path, z):
    """Issue 19: a 3D contact with mode_shape z = 1e200 printed a RuntimeWarning (overflow in the MHB's
    stuck dynamic stiffness kn phi_z^2, never checked: only the tangential phi^T k phi was) beside the
    error. The normal stiffness kn phi_rz^2 is bounded like the tangential one (MAX_MODAL = 1e300):
    one error naming the mode shape, no warning, from the loader and from `frf` and `cosim`."""
    import warnings

    d = _with(TABLE1, c_mode_shape=[[1.0, 1.0, z], [1.0, -1.0, -0.3]], c_kn=40.0, c_n0=1.0)
    del d["contacts"][0]["normal_load"]
    p = _model(tmp_path, d)
    exp = round(math.log10(40.0) + 2 * math.log10(abs(z)))
    match = (r"`contacts\[0\]\.mode_shape` is too large: the normal contact stiffness kn phi_rz\^2 of mode 0 "
             rf"\(about 10\^{exp} N/m\) must stay <= 1e\+300")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _raises(p, match)
        for argv in (("frf", "--model", str(p), *FRF), ("cosim", "--model", str(p), "--freq", "1", "--json")):
            rc, out, err = _cli(*argv)
            assert rc == 2 and re.search(match, json.loads(out)["error"]) and "Warning" not in err, (out, err)
    assert not caught, [str(w.message) for w in caught]
    d["contacts"][0]["mode_shape"][0][2] = 1e149           # kn phi_z^2 = 4e299: within the bound
    assert load_modal_model(_model(tmp_path / "ok", d)).contacts[0].mode_shape[0, 2] == 1e149
