"""``scara-tpp bench`` as a command: bad usage is one ``error:`` line and exit status 2."""

from __future__ import annotations

import json
import sys

import pytest

from optimization.app.bench.config import BenchConfig
from optimization.app.bench.execute import SchedulerError, dask_client
from optimization.app.cli import main


def _usage_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: "), err
    return err


def test_resume_needs_an_out_directory(capsys):
    assert "--resume: needs --out" in _usage_error(capsys, ["bench", "--resume"])


def test_an_unusable_out_is_refused_before_any_work(capsys, tmp_path):
    a_file = tmp_path / "file"
    a_file.write_text("")
    err = _usage_error(capsys, ["bench", "--out", str(a_file), "--count", "1"])
    assert "--out:" in err and "not a directory" in err
    err = _usage_error(capsys, ["bench", "--out", str(a_file / "below"), "--count", "1"])
    assert "--out: cannot create" in err
    err = _usage_error(capsys, ["bench", "--resume", "--out", str(tmp_path / "missing")])
    assert "--resume:" in err and "does not exist" in err


def test_the_full_bench_options_do_not_apply_to_the_other_benchmarks(capsys):
    for option in (["--workers", "2"], ["--resume"], ["--scheduler", "tcp://h:1"], ["--no-peers"]):
        err = _usage_error(capsys, ["bench", "plan", *option])
        assert f"{option[0]}: only applies to the full bench" in err
    assert "--against:" in _usage_error(capsys, ["bench", "--against", "old"])
    err = _usage_error(capsys, ["bench", "--scheduler", "tcp://h:1", "--workers", "2"])
    assert "--workers: not used with --scheduler" in err
    assert "--workers:" in _usage_error(capsys, ["bench", "--workers", "0"])


def test_scheduler_without_dask_says_what_to_install(capsys, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if it were not installed
    out = tmp_path / "new"
    err = _usage_error(capsys, ["bench", "--scheduler", "tcp://h:1", "--out", str(out)])
    assert "--scheduler:" in err and "pip install 'scara-tpp[cluster]'" in err
    assert not out.exists()  # nothing created


def test_an_unreachable_scheduler_is_a_scheduler_error():
    with pytest.raises(SchedulerError, match="cannot connect"):
        dask_client("tcp://127.0.0.1:9", timeout_s=0.5)


def test_resume_refuses_a_directory_run_with_other_settings(capsys, tmp_path):
    other = BenchConfig(seed=7, alpha=2.0)
    saved = {"settings": other.fingerprint(), "count": 100, "peers": True}
    (tmp_path / "config.json").write_text(json.dumps(saved))
    err = _usage_error(capsys, ["bench", "--count", "2", "--out", str(tmp_path), "--resume"])
    assert "other settings (alpha, seed)" in err


@pytest.mark.slow
def test_the_full_bench_without_peers_writes_every_file(capsys, tmp_path):
    argv = ["bench", "--count", "2", "--seed", "5", "--out", str(tmp_path), "--no-peers"]
    assert main([*argv, "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "skipped peer ompl: --no-peers" in out and "Table 4" in out and "wall time" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["run"]["command"].startswith("scara-tpp bench --count 2 --seed 5")
    assert summary["results"]["table5"]["naive"]["cases"] == 0
    assert all(
        t["certified"] == t["cases"] == 2
        for m, t in summary["results"]["table5"].items()
        if m != "naive"
    )
    for name in ("results.csv", "table4.md", "table5.md", "index.html", "scaling.png"):
        assert (tmp_path / name).stat().st_size > 0
