"""Fuzz: hypothesis mutates valid scenario and sweep files — types, ranges, missing and unknown keys, encodings,
torn bytes — and ``soar plan`` (scenarios) or the sweep reader must answer exit 0, 2 or 3 with at most one line on
stderr, never a traceback. Bounded (a few hundred examples, derandomised by conftest.py); nothing is flown."""
from __future__ import annotations

import contextlib
import io
import math
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.scenario import ScenarioError
from soar.batch import load_sweep
from soar.cli import main

ROOT = Path(__file__).resolve().parent.parent
BASE = tomllib.loads((ROOT / "runs" / "checks" / "one_thermal.toml").read_text())
SWEEP = tomllib.loads((ROOT / "runs" / "sweeps" / "ci-smoke.toml").read_text())

odd_floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(
    [0.0, -0.0, -1.0, 1e-300, 1e308, -1e308, 89.999, 90.0, 75.0, 75.0001, 6000.0, 15000.0, 15000.1, 1e7]))
odd_values = st.one_of(
    odd_floats, st.integers(-(2 ** 70), 2 ** 70), st.booleans(), st.text(max_size=20),
    st.sampled_from(["", "../../x", "/abs", "a\x00b", ".hidden", "goal", "gaussian", "allen", "turn-aware"]),
    st.lists(odd_floats, max_size=3), st.dictionaries(st.text(max_size=5), odd_floats, max_size=2), st.just([]))


def paths(doc, prefix=()):
    """Every (path, value) of a TOML document, tables and arrays of tables walked into."""
    for key, value in doc.items():
        yield prefix + (key,), value
        if isinstance(value, dict):
            yield from paths(value, prefix + (key,))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for i, item in enumerate(value):
                yield from paths(item, prefix + (key, i))


def copy(doc):
    return tomllib.loads(tomli_w.dumps(doc))


def set_at(doc, path, value, delete=False):
    target = doc
    for step in path[:-1]:
        target = target[step]
    if delete:
        del target[path[-1]]
    else:
        target[path[-1]] = value


@st.composite
def mutated(draw, base):
    """A valid document with one to three edits: a value replaced, a key deleted or an unknown one added."""
    doc = copy(base)
    for _ in range(draw(st.integers(1, 3))):
        where = list(paths(doc))
        if not where:
            break
        path, value = draw(st.sampled_from(where))
        action = draw(st.sampled_from(["replace", "replace", "scale", "scale", "delete", "add"]))
        if action == "scale":                   # a plausible value: the planner itself runs (exit 0 or 3)
            factor = draw(st.floats(0.05, 4.0))
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                set_at(doc, path, value * factor)
            elif isinstance(value, list) and all(isinstance(v, (int, float)) for v in value):
                set_at(doc, path, [v * factor for v in value])
        elif action == "delete":
            set_at(doc, path, None, delete=True)
        elif action == "add":
            set_at(doc, path[:-1] + (draw(st.sampled_from(["typo", "x_m", "id"])),), draw(odd_values))
        else:
            set_at(doc, path, draw(odd_values))
    return doc


def to_bytes(doc) -> bytes:
    """TOML text of the document; values TOML cannot hold (NaN in some writers) fall back to repr lines."""
    try:
        return tomli_w.dumps(doc).encode()
    except (TypeError, ValueError):
        return repr(doc).encode()


@st.composite
def damaged_bytes(draw, base):
    """A valid file's bytes, cut short, with bytes replaced, or re-encoded."""
    data = tomli_w.dumps(base).encode()
    how = draw(st.sampled_from(["cut", "flip", "latin1", "utf16", "nul"]))
    if how == "cut":
        return data[:draw(st.integers(0, len(data)))]
    if how == "flip":
        i = draw(st.integers(0, len(data) - 1))
        return data[:i] + bytes([draw(st.integers(0, 255))]) + data[i + 1:]
    if how == "latin1":
        return data.replace(b'"', b'"\xe9', 1)
    if how == "utf16":
        return data.decode().encode("utf-16")
    return data.replace(b"\n", b"\x00\n", 1)


def run_plan(tmp: Path, data: bytes) -> tuple[int, str]:
    path = tmp / "s.toml"
    path.write_bytes(data)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["plan", str(path), "-o", str(tmp / "p.json")])
    return code, err.getvalue()


def check_answer(code: int, err: str) -> None:
    assert code in (0, 2, 3), (code, err)
    assert "Traceback" not in err and "internal error" not in err, err
    if code == 2:
        assert len(err.strip().splitlines()) == 1, err


FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                         HealthCheck.too_slow])


@FUZZ
@given(doc=mutated(BASE))
def test_mutated_scenarios_plan_or_fail_cleanly(tmp_path, doc):
    check_answer(*run_plan(tmp_path, to_bytes(doc)))


@settings(FUZZ, max_examples=100)
@given(data=damaged_bytes(BASE))
def test_damaged_scenario_bytes_plan_or_fail_cleanly(tmp_path, data):
    check_answer(*run_plan(tmp_path, data))


@settings(FUZZ, max_examples=150)
@given(doc=mutated(SWEEP))
def test_mutated_sweeps_read_or_fail_cleanly(tmp_path, doc):
    doc = dict(doc)
    sweep = doc.get("sweep")
    if isinstance(sweep, dict) and isinstance(sweep.get("base"), str) and not sweep["base"].startswith("/"):
        sweep["base"] = str(ROOT / "runs" / "sweeps" / sweep["base"])
    path = tmp_path / "sweep.toml"
    path.write_bytes(to_bytes(doc))
    try:
        result = load_sweep(path)
    except ScenarioError as exc:
        assert len(str(exc).splitlines()) == 1
        return
    assert 1 <= result["samples"] and all(math.isfinite(v) for spec in result["vary"].values() for v in spec[1:])


# --- command-line arguments: each option's bad values are exit 2 in one line, and nothing bad succeeds ---------
ONE_THERMAL = ROOT / "runs" / "checks" / "one_thermal.toml"
DEMO = ROOT / "runs" / "demo.toml"
odd_arguments = st.one_of(
    st.sampled_from(["nan", "-nan", "NaN", "inf", "-inf", "1e400", "-1e400", "-1", "0", "-0", "0.0", "0.1", "0.2",
                     "0.19999", "abc", "", " ", "1_0", "0x10", "1e-300", "2", "5", "-5", "4294967295", "4294967296",
                     "bogus:::", "127.0.0.1:1", "host:0", "host:99999", "rerun+http://h:1/proxy", "ftp://h:1",
                     ":1", "h:", "--", "-1e-9"]),
    st.floats().map(repr), st.integers(-2 ** 40, 2 ** 40).map(str), st.text(max_size=8))


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _whole(text: str) -> int | None:
    try:
        return int(text)
    except ValueError:
        return None


def _address(text: str) -> bool:
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(text if "://" in text else f"rerun+http://{text}/proxy")
        return parts.scheme in ("rerun", "rerun+http", "rerun+https") and bool(parts.hostname) and parts.port is not None
    except ValueError:
        return False


#: (arguments before the value, the option, whether a value is good: the oracle, written from the --help text).
OPTIONS = {
    "plan --time-limit": (["plan", ONE_THERMAL], "--time-limit",
                          lambda v: (x := _number(v)) is not None and math.isfinite(x) and x > 0),
    "plan --seed": (["plan", ONE_THERMAL], "--seed", lambda v: (n := _whole(v)) is not None and 0 <= n < 2 ** 32),
    "plan --iterations": (["plan", ONE_THERMAL], "--iterations", lambda v: (n := _whole(v)) is not None and n >= 1),
    "export-mission --tolerance": (["export-mission", "{plan}", "--scenario", DEMO, "-o", "{out}"], "--tolerance",
                                   lambda v: (x := _number(v)) is not None and math.isfinite(x) and x >= 0.2),
    "fly --seed": (["fly", ONE_THERMAL], "--seed", lambda v: (n := _whole(v)) is not None and 0 <= n < 2 ** 32),
    "fly --rerun connect": (["fly", ONE_THERMAL], "--rerun connect", _address),
    "batch --workers": (["batch", "sweep.toml"], "--workers", lambda v: (n := _whole(v)) is not None and n >= 1),
    "batch --dask-local": (["batch", "sweep.toml"], "--dask-local", lambda v: (n := _whole(v)) is not None and n >= 1),
    "polar --bank-limit": (["polar", "coopsoar-uav"], "--bank-limit",
                           lambda v: (x := _number(v)) is not None and math.isfinite(x) and 0 < x < 90),
    "field --alt": (["field", DEMO, "--png", "f.png"], "--alt",
                    lambda v: (x := _number(v)) is not None and math.isfinite(x) and x >= 0),
}
PARSED_ONLY = ("fly", "batch", "polar", "field")    # a good value would fly, measure or draw for seconds


class Hang(BaseException):
    """A command that outlived its deadline."""


@contextlib.contextmanager
def deadline(seconds: float):
    import signal

    def expired(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="module")
def demo_plan_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("fuzz-plan") / "plan.json"
    assert main(["plan", str(DEMO), "-o", str(path)]) == 0
    return path


def run_option(tmp: Path, plan: Path, case: str, value: str) -> tuple[int, str]:
    """The command with the option's value; those of ``PARSED_ONLY`` are only parsed."""
    from soar.cli import build_parser, joined_rerun

    before, option, _ = OPTIONS[case]
    argv = [str(a).format(plan=plan, out=tmp / "m") for a in before]
    argv += ["--rerun", "connect", value] if option == "--rerun connect" else [f"{option}={value}"]
    if argv[0] == "plan":
        argv += ["-o", str(tmp / "p.json")]
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()), deadline(60):
        try:
            if argv[0] in PARSED_ONLY:
                build_parser().parse_args(joined_rerun(argv))
                code = 0
            else:
                code = main(argv)
        except SystemExit as exc:
            code = exc.code
    return code, err.getvalue()


@settings(FUZZ, max_examples=200)
@given(case=st.sampled_from(sorted(OPTIONS)), value=odd_arguments)
def test_odd_option_values_are_refused_in_one_line_or_taken_rightly(tmp_path, demo_plan_file, case, value):
    code, err = run_option(tmp_path, demo_plan_file, case, value)
    check_answer(code, err)
    good = OPTIONS[case][2](value)
    assert (code == 2) == (not good) or (code == 3 and good), (case, value, code, err)


@settings(FUZZ, max_examples=60)
@given(value=odd_arguments)
def test_odd_numbers_in_the_environment_are_named_before_a_flight(value):
    from soar.cli import environment_problem

    if "\x00" in value:                              # the environment cannot hold it
        return
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("COOPSOAR_RRD_FLUSH_S", value)
        problem = environment_problem()
    good = (x := _number(value)) is not None and math.isfinite(x) and x > 0
    assert (problem is None) == good, (value, problem)
