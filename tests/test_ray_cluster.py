"""A real Ray cluster started the way a user starts one (`ray start --head`, then a second
node with `ray start --address`), on 127.0.0.1: `generate --ray ADDRESS` survives a label
worker killed mid-run and gives the process pool's content hash; `evaluate --ray ADDRESS`
and `evaluate-teams --ray ADDRESS` give the pool's episodes apart from timings; `generate
--ray` alone keeps to a local instance beside it."""

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cograsp_ms.dataset.generate import GenerateOptions, generate
from cograsp_ms.dataset.splits import load_split

RAY = str(Path(sys.executable).with_name("ray"))
COGRASP = [sys.executable, "-m", "cograsp_ms.cli"]

pytestmark = pytest.mark.slow


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _node(args: list[str], log: Path) -> subprocess.Popen:
    """A `ray start ... --block` node in its own session (so it and every process it starts
    go with one signal, without `ray stop`, which would stop every Ray on the machine)."""
    common = ["--num-cpus", "1", "--block", "--disable-usage-stats", "--node-ip-address", "127.0.0.1"]
    return subprocess.Popen([RAY, "start", *args, *common], stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True)


def _answers(port: int) -> bool:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=1).close()
        return True
    except OSError:
        return False


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    logs = tmp_path_factory.mktemp("ray_logs")
    temp = Path(f"/tmp/cograsp_ray_{os.getpid()}")  # short: Ray's socket paths live under it
    # Ray's token authentication (on by default): one token for the nodes and every client,
    # as a user copies it to each machine (README), here a file of the test's own
    token = logs / "auth_token"
    token.write_text(secrets.token_hex(32))
    env = pytest.MonkeyPatch()
    env.setenv("RAY_AUTH_TOKEN_PATH", str(token))
    port = _free_port()
    head = _node(["--head", "--port", str(port), "--include-dashboard", "false", "--temp-dir", str(temp)], logs / "head.log")
    nodes = [head]
    try:
        deadline = time.monotonic() + 120
        while not _answers(port):
            assert head.poll() is None and time.monotonic() < deadline, (logs / "head.log").read_text()[-2000:]
            time.sleep(0.5)
        nodes.append(_node(["--address", f"127.0.0.1:{port}"], logs / "worker.log"))
        yield f"127.0.0.1:{port}"
    finally:
        for node in nodes:
            if node.poll() is None:
                os.killpg(node.pid, signal.SIGTERM)
        for node in nodes:  # a blocked `ray start` takes its time to exit: a few seconds, then SIGKILL
            try:
                node.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(node.pid, signal.SIGKILL)
                node.wait(timeout=30)
        for node in nodes:  # anything of the session left behind
            try:
                os.killpg(node.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        shutil.rmtree(temp, ignore_errors=True)
        env.undo()


def _label_workers() -> list[int]:
    done = subprocess.run(["pgrep", "-f", "ray::label_record"], capture_output=True, text=True)
    return [int(pid) for pid in done.stdout.split()]


def test_generate_on_a_cluster_survives_a_killed_worker_and_gives_the_pools_hash(cluster, smoke_dataset, tmp_path):
    reference = smoke_dataset[1]["content_sha256"]
    run = subprocess.Popen(
        [*COGRASP, "generate", "--split", "smoke", "--out", str(tmp_path / "ray.h5"), "--ray", cluster, "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    killed = None
    while run.poll() is None and killed is None:
        workers = _label_workers()
        if workers:
            os.kill(workers[0], signal.SIGKILL)
            killed = workers[0]
        time.sleep(0.2)
    out, err = run.communicate(timeout=900)
    assert run.returncode == 0, err[-3000:]
    assert killed is not None, "no label task was seen running to kill"
    assert json.loads(out.strip().splitlines()[-1])["content_sha256"] == reference


def test_a_local_instance_gives_the_pools_hash_beside_a_running_cluster(cluster, smoke_dataset, tmp_path, monkeypatch):
    """`--ray` alone starts a local instance with two workers, even where a cluster that
    `ray start` left runs and RAY_ADDRESS names it (ray.init without an address joins that
    one, and refuses a CPU count there); its hash is the two-worker pool's."""
    monkeypatch.setenv("RAY_ADDRESS", cluster)
    _, pool = smoke_dataset
    ray = generate(load_split("smoke"), tmp_path / "ray2.h5", GenerateOptions(workers=2, use_ray=True))
    assert ray["content_sha256"] == pool["content_sha256"] and 1 <= ray["label_workers"] <= 2
    # each labelling process's peak resident memory, as the process measured it
    assert pool["label_workers"] == 2 and all(50 * 2**20 < rss < 2**34 for rss in pool["label_worker_peak_rss_bytes"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ray2.h5"]


def _without_timings(value):
    """Episodes as they compare across backends: every duration dropped (keys in *_s and *seconds*)."""
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items() if not (k.endswith("_s") or "seconds" in k)}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def test_evaluate_on_a_cluster_gives_the_pools_episodes(cluster, tmp_path):
    episodes = {}
    for name, backend in (("pool", ["--workers", "1"]), ("ray", ["--ray", cluster])):
        policy = ["--policy", "random", "--k", "1", "--baselines"]  # one seeded pair planned (and executed if feasible)
        argv = [*COGRASP, "evaluate", "--split", "smoke", "--limit", "1", *policy, "--out", str(tmp_path / name), *backend, "--json"]
        done = subprocess.run(argv, capture_output=True, text=True, timeout=1200)
        assert done.returncode in (0, 1), done.stderr[-3000:]
        lines = (tmp_path / name / "episodes.jsonl").read_text().splitlines()[1:]
        episodes[name] = [_without_timings(json.loads(line)) for line in lines]
    assert len(episodes["pool"]) == 1 and episodes["pool"][0]["attempts"]
    assert episodes["ray"] == episodes["pool"]


def test_evaluate_teams_on_a_cluster_gives_the_pools_episodes(cluster, team_split, tmp_path):
    """Three-robot scenarios: the triples labelled and ranked on the cluster are the pool's."""
    _, folder = team_split
    episodes = {}
    for name, backend in (("pool", ["--workers", "1"]), ("ray", ["--ray", cluster])):
        argv = [*COGRASP, "evaluate-teams", "--split", str(folder / "split.json"), "--k", "1", "3", "--out", str(tmp_path / name), *backend, "--json"]
        done = subprocess.run(argv, capture_output=True, text=True, timeout=1200)
        assert done.returncode == 0, done.stderr[-3000:]
        lines = (tmp_path / name / "episodes.jsonl").read_text().splitlines()[1:]
        episodes[name] = [_without_timings(json.loads(line)) for line in lines]
    assert [e["policy"] for e in episodes["pool"]] == ["ce", "ce_screened", "random"]
    assert episodes["pool"][0]["feasible_triples"] > 0
    assert episodes["ray"] == episodes["pool"]
