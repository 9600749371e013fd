"""Only a ParameterError is the input's fault (422, exit 2); anything else is a bug (500 with a log line, exit 1 with
one line and the traceback only with CABLELINK_DEBUG=1); the API and the CLI refuse in the same words; the caps
and the simulator's options are one object each (issue 22 item 1)."""
from __future__ import annotations

import logging

import pytest
from fastapi.testclient import TestClient

from cablelink.server.app import create_app
from cablelink.server.cli import main
from cablelink.solver.errors import ParameterError, refusal
from cablelink.solver.frequencies import analyse
from cablelink.solver.frequency_equation import SolverError
from cablelink.solver.limits import LIMITS, Limits
from cablelink.solver.parameters import PARAMETER_NAMES, Rig
from cablelink.solver.simulation import simulate
from cablelink.solver.simulation.options import SimulationOptions

PLANTED = {"value": ValueError("planted"), "arithmetic": ZeroDivisionError("planted"),
           "overflow": OverflowError("planted"), "type": TypeError("planted")}


@pytest.fixture(scope="module")
def planted_client():
    """The app with one route more that raises what its path names (an unexpected exception planted in a
    route), served without re-raising, as uvicorn serves it."""
    app = create_app(viser_port=None)

    def planted(kind: str):
        if kind == "parameter":
            raise ParameterError("k", "planted refusal")
        if kind == "solver":
            raise SolverError("params", "planted: cannot be solved to full precision")
        raise PLANTED[kind]

    app.add_api_route("/api/planted/{kind}", planted, methods=["GET"])
    with TestClient(app, raise_server_exceptions=False) as c:
        yield c


@pytest.mark.parametrize("kind", sorted(PLANTED))
def test_unexpected_exception_is_a_500_with_a_log_line(planted_client, caplog, kind):
    with caplog.at_level(logging.ERROR, logger="cablelink.api"):
        r = planted_client.get(f"/api/planted/{kind}")
    assert r.status_code == 500, r.text
    assert r.json() == {"detail": f"internal error: {type(PLANTED[kind]).__name__}"}
    lines = [rec for rec in caplog.records if rec.name == "cablelink.api" and "/api/planted/" in rec.getMessage()]
    assert len(lines) == 1 and lines[0].exc_info is not None


def test_parameter_error_is_a_422_naming_the_field(planted_client):
    r = planted_client.get("/api/planted/parameter")
    assert r.status_code == 422
    assert r.json()["detail"][0]["field"] == "k" and r.json()["detail"][0]["msg"] == "k: planted refusal"


def test_solver_error_keeps_its_documented_422_type(planted_client):
    """docs/api.md: ``solver_range`` (field ``params``) when the solver cannot resolve an extreme but valid rig."""
    r = planted_client.get("/api/planted/solver")
    assert r.status_code == 422
    item = r.json()["detail"][0]
    assert (item["type"], item["field"], item["loc"]) == ("solver_range", "params", ["body", "params"])


def test_cli_internal_error_is_exit_1_one_line_traceback_only_with_debug(monkeypatch, capsys):
    import cablelink.server.commands.freq as freq

    def broken(*args, **kwargs):
        raise ValueError("planted")

    monkeypatch.setattr(freq, "analyse", broken)
    monkeypatch.delenv("CABLELINK_DEBUG", raising=False)
    assert main(["freq"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("cablelink: internal error: ValueError: planted (a bug")
    monkeypatch.setenv("CABLELINK_DEBUG", "1")
    assert main(["freq"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("cablelink: internal error: ValueError: planted") and "Traceback (most recent call last)" in err
    assert "in broken" in err


def _cli_refusal(argv, capsys) -> str:
    assert main(argv) == 2
    line = capsys.readouterr().err
    assert line.startswith("cablelink: error: ") and line.count("\n") == 1
    return line.removeprefix("cablelink: error: ").strip()


@pytest.mark.parametrize("name, value", [("EI", -1.0), ("s_m", 0.9), ("k_s", 0.0), ("Ei", 1.0), ("T0", 6.0)])
def test_api_and_cli_refuse_in_the_same_words(client, capsys, name, value):
    """One message builder: the CLI's line is the API's 422 msg (a domain the schema checks, a station or a
    buckling the solver checks, an unknown name), in the solver's words where the solver refuses it."""
    cli = _cli_refusal(["freq", "--set", f"{name}={value}"], capsys)
    r = client.post("/api/frequencies", json={"params": {name: value}})
    assert r.status_code == 422
    assert [d["msg"] for d in r.json()["detail"]] == [cli]
    if name in PARAMETER_NAMES:
        with pytest.raises(ParameterError) as err:
            analyse(Rig().replace(**{name: value}), 1)        # the rig's check, or the solver's (buckling)
        assert cli == refusal(err.value)
    else:
        assert cli.startswith("Ei: unknown parameter 'Ei' (did you mean EI? known: EI, rho,")


def test_cli_samples_refusal_is_the_solvers(capsys):
    """``cablelink simulate`` and the simulator refuse the same output samples (one cap) with the same sentence."""
    duration, fs = 1000.0, LIMITS.run_samples / 1000.0 * 1.01
    with pytest.raises(ParameterError) as solver:
        simulate(Rig(), duration=duration, fs=fs)
    assert solver.value.name == "fs" and f"{LIMITS.run_samples:.3g}" in solver.value.reason
    assert _cli_refusal(["simulate", "--duration", f"{duration!r}", "--fs", f"{fs!r}"], capsys) == str(solver.value)


def test_model_modes_refusal_is_the_solvers(capsys):
    with pytest.raises(ParameterError) as solver:
        SimulationOptions(modes=LIMITS.model_modes + 1)
    assert _cli_refusal(["simulate", "--modes", str(LIMITS.model_modes + 1)], capsys) == str(solver.value)
    assert _cli_refusal(["shape", "--modes", str(LIMITS.model_modes + 1)], capsys) == str(solver.value)


def test_limits_from_the_environment():
    env = {"CABLELINK_LIMIT_REQUEST_SAMPLES": "1e6", "CABLELINK_LIMIT_MIN_STEP_S": "2e-6", "PATH": "/bin"}
    limits = Limits.from_environment(env)
    assert limits.request_samples == 1_000_000 and isinstance(limits.request_samples, int)
    assert limits.min_step_s == 2e-6 and limits.model_modes == Limits().model_modes
    for variable, text in (("CABLELINK_LIMIT_MODEL_MODES", "2.5"), ("CABLELINK_LIMIT_RUN_SAMPLES", "-1"),
                           ("CABLELINK_LIMIT_RUN_SAMPLES", "lots"), ("CABLELINK_LIMIT_RUN_SAMPLE", "1")):
        with pytest.raises(ParameterError) as err:
            Limits.from_environment({variable: text})
        assert err.value.name == variable


def test_api_options_are_typed(client):
    """``options`` is the solver's SimulationOptions: its names, the request's caps (modes within the model's), a
    wrong type or an unknown name a 422 naming it."""
    for options, field in (({"modes": LIMITS.request_modes + 1}, "modes"), ({"drive": "pedal"}, "drive"),
                           ({"axial_softening": 1}, "axial_softening"), ({"frame_points": 1}, "frame_points"),
                           ({"max_stepp": 0.01}, "max_stepp")):
        r = client.post("/api/simulate", json={"duration": 1.0, "fs": 50.0, "options": options})
        assert r.status_code == 422 and [d["field"] for d in r.json()["detail"]] == [field], r.text
    schema = client.get("/openapi.json").json()["components"]["schemas"]["SimulationOptionsRequest"]
    assert tuple(schema["properties"]) == SimulationOptions.names()
    assert LIMITS.request_modes <= LIMITS.model_modes


def test_a_shaping_study_of_a_zero_move_is_refused_not_a_500(client):
    """Found by the fuzz run once a ZeroDivisionError was no longer a 422: a move of 0 degrees leaves no residual
    vibration, so the shaped/unshaped percentages would be 0/0; refused naming the angle."""
    r = client.post("/api/shape", json={"angle_deg": 0.0, "delta_num": 3, "duration": 6.0, "fs": 100.0})
    assert r.status_code == 422, r.text
    assert [d["field"] for d in r.json()["detail"]] == ["angle"] and "no residual vibration" in r.text


def test_a_move_shorter_than_the_smallest_step_is_refused_not_a_500(client):
    """Found by the fuzz run: a move time of 5e-324 s (schema-valid, > 0) overflowed t / move_time into a
    ZeroDivisionError, once a 422 "cannot handle"; now the manoeuvre refuses it, naming move_time."""
    r = client.post("/api/shape", json={"move_time": 5e-324, "delta_num": 3})
    assert r.status_code == 422, r.text
    assert [d["field"] for d in r.json()["detail"]] == ["move_time"]
