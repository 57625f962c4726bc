"""Who may run code on our workers: `csgbench cluster certs`, `cluster local --tls`, and a
sweep that connects with `--tls`; a client without the cluster's certificates is refused."""
import os
import signal
import subprocess
import sys

import pytest

from tests.local_cluster import repo_env, start_local_cluster


@pytest.mark.slow
def test_a_tls_cluster_takes_only_holders_of_its_certificates(tmp_path):
    pytest.importorskip("distributed")
    from distributed import Client
    from csgbench.harness.cluster_tls import make_certs, security
    certs = make_certs(tmp_path / "tls")
    other = make_certs(tmp_path / "other")   # another CA: not this cluster's
    proc, address, log = start_local_cluster(
        tmp_path, ["--workers", "1", "--port", "0", "--tls", str(certs)], scheme="tls",
        timeout_s=120)
    try:
        assert address, log.read_text()[-3000:]   # loopback, TLS
        with Client(address, security=security(certs), timeout="30s") as c:
            assert c.submit(sum, [1, 2]).result(timeout=60) == 3
        for sec in (None, security(other)):
            with pytest.raises(Exception):
                kw = {"security": sec} if sec else {}
                Client(address.replace("tls://", "tcp://") if sec is None else address,
                       timeout="5s", **kw).close()
        # a sweep through it with --tls; without --tls a tls:// scheduler is a clear error
        out = tmp_path / "r.jsonl"
        base = [sys.executable, "-m", "csgbench.harness.cli", "run", "--case", "cube_sphere_sphere:res=8",
                "--evaluator", "manifold3d", "--no-reference", "--no-progress", "--warmup", "0",
                "--executor", "dask", "--scheduler", address, "--out", str(out)]
        p = subprocess.run(base, env=repo_env(), capture_output=True, text=True, timeout=300)
        assert p.returncode == 2 and "give --tls DIR" in p.stderr and "Traceback" not in p.stderr
        p = subprocess.run(base + ["--tls", str(certs)], env=repo_env(), capture_output=True,
                           text=True, timeout=300)
        assert p.returncode == 0, p.stderr[-2000:]
        from csgbench.harness.records import read_records
        assert [r["status"] for r in read_records(out)] == ["ok"]
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=60)
