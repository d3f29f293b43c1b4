"""`vlbc eval --cluster`: the episodes on a Dask cluster equal the local pool's, seed for seed.

Every cluster here is a ``distributed.LocalCluster`` on 127.0.0.1, started by the test;
the tests that need ``distributed`` (the extra ``cluster``) skip without it.
"""

from __future__ import annotations

import json
import socket
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from episode_fakes import FakeEpisodes

from vlbc.compiler.compile import compile_spec
from vlbc.compiler.spec_loader import load_spec
from vlbc.compiler.tree_ir import TreeIR
from vlbc.runtime import cli
from vlbc.runtime.evaluation import cluster as cluster_module
from vlbc.runtime.evaluation import episode
from vlbc.runtime.evaluation.cluster import (
    ClusterExtraMissingError,
    ClusterNoWorkersError,
    ClusterThreadsError,
    ClusterUnreachableError,
    ClusterVersionMismatchError,
    Mismatch,
    connect_cluster,
    mismatches,
    run_checked,
    worker_identity,
)
from vlbc.runtime.evaluation.episode import EpisodeConfig, EpisodeResult
from vlbc.runtime.evaluation.evaluate import EvalReport, evaluate_many

# two clusters at once: the second scheduler's HTTP server takes another loopback port than 8787
pytestmark = pytest.mark.filterwarnings("ignore:Port 8787 is already in use:UserWarning")

SPEC = Path(__file__).resolve().parents[2] / "specs" / "plugpen.yaml"  # ~2 s an episode
COMPARED = ("seed", "success", "reason", "failure_class", "repairs", "sim_time_s", "metrics", "repair_log")


@pytest.fixture(scope="module")
def address() -> Iterator[str]:
    """A two-worker LocalCluster on the loopback interface, one thread per worker process."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as local:
        yield str(local.scheduler_address)


@pytest.fixture(scope="module")
def plugpen_tree() -> TreeIR:
    return compile_spec(load_spec(SPEC))


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _per_seed(reports: list[EvalReport]) -> list[list[dict[str, Any]]]:
    return [[{key: e.summary()[key] for key in COMPARED} for e in r.episodes] for r in reports]


def test_a_cluster_run_equals_the_local_run_seed_for_seed(
    address: str, plugpen_tree: TreeIR, tmp_path: Path
) -> None:
    groups = [(plugpen_tree, EpisodeConfig(perception="oracle", seed=100))]
    stream = tmp_path / "cluster.episodes.jsonl"

    local = evaluate_many(groups, trials=2, progress=False)
    remote = evaluate_many(groups, trials=2, progress=False, stream=stream, cluster=address)

    assert _per_seed(remote) == _per_seed(local)
    assert [e.seed for e in remote[0].episodes] == [100, 101]
    streamed = [json.loads(line)["episode"]["seed"] for line in stream.read_text().splitlines()]
    assert streamed == [100, 101]
    ran_on = {"address": address, "workers": 2, "hosts": ["127.0.0.1"]}
    assert remote[0].to_json()["environment"]["cluster"] == ran_on  # type: ignore[index]
    assert "cluster" not in local[0].to_json()["environment"]  # type: ignore[operator]


def test_the_cli_evaluates_on_the_cluster_and_resumes_a_local_run(
    address: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "eval.json"
    common = ["eval", str(SPEC), "--perception", "oracle", "--seed", "100", "--json", str(out), "-q"]
    assert cli.main([*common, "--trials", "1"]) == cli.EXIT_OK
    capsys.readouterr()

    csv = tmp_path / "e.csv"
    code = cli.main([*common, "--trials", "2", "--resume", "--cluster", address, "--csv", str(csv)])

    printed = capsys.readouterr().out
    cell = json.loads(out.read_text())["cells"][0]
    assert code == cli.EXIT_OK
    assert "2 episodes in" in printed and f"with 2 worker(s) of the cluster at {address}" in printed
    assert [e["seed"] for e in cell["episodes"]] == [100, 101]
    assert cell["environment"]["cluster"] == {"address": address, "workers": 2, "hosts": ["127.0.0.1"]}
    assert len((tmp_path / "eval.episodes.jsonl").read_text().splitlines()) == 2
    assert len(csv.read_text().splitlines()) == 3  # header + 2 episodes


def test_a_worker_of_another_commit_is_refused_naming_the_difference(
    address: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    theirs = worker_identity()["commit"]
    monkeypatch.setattr(cluster_module, "worker_identity", lambda: {**worker_identity(), "commit": "abc123"})

    with pytest.raises(ClusterVersionMismatchError) as error:
        connect_cluster(address)

    assert len(error.value.mismatches) == 2  # both workers
    assert {(m.key, m.worker_value, m.client_value) for m in error.value.mismatches} == {
        ("commit", theirs, "abc123")
    }
    assert address in str(error.value) and "'.[cluster]'" in str(error.value)


def test_mismatches_name_every_differing_and_missing_value() -> None:
    client = {"vlbc": "0.1.0", "commit": "a", "mujoco": "4.0.1"}
    worker = {"vlbc": "0.1.0", "commit": "b", "extra": "1"}

    found = mismatches("tcp://127.0.0.1:1", worker, client)

    assert found == [
        Mismatch("tcp://127.0.0.1:1", "commit", "b", "a"),
        Mismatch("tcp://127.0.0.1:1", "mujoco", "missing", "4.0.1"),
        Mismatch("tcp://127.0.0.1:1", "extra", "1", "missing"),
    ]


def test_without_the_extra_the_error_names_the_install_command(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError

    with pytest.raises(ClusterExtraMissingError) as error:
        connect_cluster("tcp://127.0.0.1:8786")

    assert "pip install -c constraints.txt -e '.[cluster]'" in str(error.value)


def test_the_cli_exits_2_without_the_extra_before_touching_the_stream(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    out = tmp_path / "eval.json"
    stream = tmp_path / "eval.episodes.jsonl"
    stream.write_text("kept\n")

    code = cli.main(
        ["eval", str(SPEC), "--trials", "1", "--json", str(out), "--cluster", "tcp://127.0.0.1:1"]
    )

    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT
    assert "'.[cluster]'" in err and "Traceback" not in err
    assert stream.read_text() == "kept\n" and not out.exists()


def test_an_unreachable_scheduler_is_named_with_its_address_and_timeout() -> None:
    pytest.importorskip("distributed")
    where = f"tcp://127.0.0.1:{_free_port()}"

    with pytest.raises(ClusterUnreachableError) as error:
        connect_cluster(where, timeout_s=1.0)

    assert (error.value.address, error.value.timeout_s) == (where, 1.0)
    assert where in str(error.value) and "1 s" in str(error.value)


def test_the_cli_exits_2_on_an_unreachable_scheduler_without_a_traceback(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("distributed")
    monkeypatch.setattr(cluster_module, "CONNECT_TIMEOUT_S", 1.0)
    where = f"tcp://127.0.0.1:{_free_port()}"

    out = tmp_path / "e.json"
    code = cli.main(["eval", str(SPEC), "--trials", "1", "--json", str(out), "--cluster", where])

    err = capsys.readouterr().err
    assert code == cli.EXIT_BAD_INPUT
    assert f"no Dask scheduler reachable at {where!r} within 1 s" in err and "Traceback" not in err


def test_a_scheduler_without_workers_is_named() -> None:
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=0, processes=True, host="127.0.0.1", dashboard_address=None
        ) as empty,
        pytest.raises(ClusterNoWorkersError) as error,
    ):
        connect_cluster(str(empty.scheduler_address), timeout_s=1.0)

    assert "--nthreads 1 --nworkers N" in str(error.value)


def test_workers_with_several_threads_are_refused() -> None:
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=True, host="127.0.0.1", dashboard_address=None
        ) as threaded,
        pytest.raises(ClusterThreadsError) as error,
    ):
        connect_cluster(str(threaded.scheduler_address))

    assert list(error.value.threads.values()) == [2]


@pytest.mark.parametrize(
    ("extra", "named"), [(["--workers", "2"], "--workers 2"), (["--consecutive", "2"], "--consecutive")]
)
def test_the_cli_refuses_cluster_with_options_it_cannot_go_with(
    extra: list[str], named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["eval", str(SPEC), "--cluster", "tcp://127.0.0.1:1", "--json", str(tmp_path / "e.json"), *extra]

    assert cli.main(args) == cli.EXIT_BAD_INPUT
    assert f"--cluster with {named}" in capsys.readouterr().err


def test_an_episode_on_a_worker_that_differs_from_the_client_is_refused(plugpen_tree: TreeIR) -> None:
    pytest.importorskip("distributed")
    client = {**worker_identity(), "numpy": "0.0"}

    with pytest.raises(ClusterVersionMismatchError) as error:
        run_checked(plugpen_tree, EpisodeConfig(perception="oracle", seed=100), client, "tcp://127.0.0.1:1")

    assert [(m.key, m.client_value) for m in error.value.mismatches] == [("numpy", "0.0")]


def test_records_come_in_seed_order_when_a_later_seed_finishes_first(
    monkeypatch: pytest.MonkeyPatch, plugpen_tree: TreeIR, tmp_path: Path
) -> None:
    distributed = pytest.importorskip("distributed")
    fake = FakeEpisodes()

    def first_seed_slow(tree: TreeIR, config: EpisodeConfig, **kwargs: object) -> EpisodeResult:
        if config.seed == 100:
            time.sleep(1.0)  # seed 101 finishes first, on the other worker
        return fake(tree, config, **kwargs)

    monkeypatch.setattr(episode, "run_episode", first_seed_slow)  # the in-process workers see it
    stream = tmp_path / "out.episodes.jsonl"
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=None,
    ) as local:
        report = evaluate_many(
            [(plugpen_tree, EpisodeConfig(seed=100))],
            2,
            progress=False,
            stream=stream,
            cluster=str(local.scheduler_address),
        )

    assert fake.seeds_run == [101, 100]
    assert [e.seed for e in report[0].episodes] == [100, 101]
    assert [json.loads(line)["episode"]["seed"] for line in stream.read_text().splitlines()] == [100, 101]
