"""aclm-bench argument handling and the runner's configuration checks (fast, no planning)."""
from __future__ import annotations

import pytest

from aclm_planner.bench.cli import build_parser, main
from aclm_planner.bench.runner import BenchConfig, jsonable


def test_bench_parser__defaults_are_the_protocol():
    args = build_parser().parse_args([])
    assert (args.campaign, args.cases, args.scenario, args.seed) == ("airspace", 1000, "dc", 0)
    assert (args.wind_kt, args.wind_from_deg, args.airframe) == (7.0, 290.0, "c182_paper")


@pytest.mark.parametrize("argv", [["--cases", "0"], ["--workers", "0"], ["--seed", "-1"], ["--deadline", "0"]])
def test_bench_main__bad_arguments_exit_2(argv, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    assert "aclm-bench" in capsys.readouterr().err


def test_bench_main__unknown_campaign_is_an_argparse_error():
    with pytest.raises(SystemExit) as exc:
        main(["--campaign", "ground"])
    assert exc.value.code == 2


def test_bench_main__unknown_airframe_exit_2_with_reason(tmp_path, capsys):
    assert main(["--cases", "1", "--airframe", "no_such_airframe", "--out", str(tmp_path), "--no-progress"]) == 2
    assert "no_such_airframe" in capsys.readouterr().err


def test_bench_config__rejects_unknown_campaign():
    with pytest.raises(ValueError, match="campaign"):
        BenchConfig(campaign="ground")


def test_jsonable__non_finite_floats_become_null():
    assert jsonable({"a": float("inf"), "b": [1.0, float("nan")], "c": (2, "x")}) == {"a": None, "b": [1.0, None],
                                                                                      "c": [2, "x"]}
