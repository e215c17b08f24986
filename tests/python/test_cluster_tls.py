"""python -m cluster dask over TLS (issue 16, item 3; docs/distributed.md, trust model).

A throwaway CA and certificates are made with the openssl command-line tool
(distributed's Security.temporary() needs the `cryptography` package, which
is not a dependency); a LocalCluster on 127.0.0.1 listens on tls:// only.
The small sweep runs through it with --tls-ca-file/--tls-cert/--tls-key.
The negative cases: a plain tcp:// client, a client whose certificate another
CA signed, and TLS options that do not fit the address are all refused,
each within seconds.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time

import distributed  # required by requirements.txt (pinned in constraints.txt): a missing install fails here, it does not skip
import pytest

from conftest_tools import REPO

sys.path.insert(0, str(REPO))
import cluster_support as ct  # noqa: E402

LEAF_EXT = """basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyEncipherment
extendedKeyUsage = serverAuth, clientAuth
subjectAltName = IP:127.0.0.1
"""


def openssl(*args, cwd):
    p = subprocess.run(["openssl", *args], cwd=str(cwd), capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, f"openssl {' '.join(args)}: {p.stderr}"


def make_ca(d, name):
    """A self-signed CA: (certificate, key) paths."""
    openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-days", "1",
            "-subj", f"/CN={name}", "-keyout", f"{name}.key", "-out", f"{name}.pem", cwd=d)
    return d / f"{name}.pem", d / f"{name}.key"


def make_leaf(d, name, ca):
    """A certificate for `name` signed by ca, for both ends of a connection: (certificate, key) paths."""
    (d / "leaf.ext").write_text(LEAF_EXT)
    openssl("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-subj", f"/CN={name}",
            "-keyout", f"{name}.key", "-out", f"{name}.csr", cwd=d)
    openssl("x509", "-req", "-in", f"{name}.csr", "-CA", str(ca[0]), "-CAkey", str(ca[1]), "-CAcreateserial",
            "-days", "1", "-extfile", "leaf.ext", "-out", f"{name}.pem", cwd=d)
    return d / f"{name}.pem", d / f"{name}.key"


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    if not shutil.which("openssl"):
        pytest.fail("the openssl command-line tool is needed to make the test's certificates")
    d = tmp_path_factory.mktemp("tls")
    ca = make_ca(d, "ca")
    other_ca = make_ca(d, "other-ca")
    return {"ca": ca[0], "node": make_leaf(d, "node", ca), "client": make_leaf(d, "client", ca),
            "stranger": make_leaf(d, "stranger", other_ca)}


@pytest.fixture(scope="module")
def tls_cluster(certs):
    if not os.access(ct.compare_binary(), os.X_OK):
        pytest.fail(f"compare binary {ct.compare_binary()} is not built")
    node_cert, node_key = (str(p) for p in certs["node"])
    sec = distributed.Security(require_encryption=True, tls_ca_file=str(certs["ca"]),
                               tls_scheduler_cert=node_cert, tls_scheduler_key=node_key,
                               tls_worker_cert=node_cert, tls_worker_key=node_key,
                               tls_client_cert=node_cert, tls_client_key=node_key)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  protocol="tls://", security=sec, dashboard_address=None,
                                  scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}, resources={"cores": 1},
                                  silence_logs=50) as c:
        yield c


def tls_args(certs, who="client"):
    cert, key = certs[who]
    return ("--tls-ca-file", str(certs["ca"]), "--tls-cert", str(cert), "--tls-key", str(key))


def test_the_small_sweep_runs_over_tls(tls_cluster, certs, tmp_path):
    assert tls_cluster.scheduler_address.startswith("tls://127.0.0.1:")
    summary = tmp_path / "s.json"
    p = ct.cluster_cli("dask", str(ct.SMALL_SWEEP), "--scheduler", tls_cluster.scheduler_address,
                       "--cache", str(tmp_path / "cache"), "--out", str(tmp_path / "out"), "--summary", str(summary),
                       "--wait-workers", "30", *tls_args(certs), timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    s = json.loads(summary.read_text())
    assert s["ran"] == s["total"] == 10 and not s["failures"]
    assert len(ct.load_table(str(tmp_path / "out"))["rows"]) == s["rows"] > 0
    assert "unencrypted" not in p.stderr  # the tcp:// note is not given for tls://


def refused(p, t0, *words):
    assert p.returncode == 2 and all(w in p.stderr for w in words), p.stdout + p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert time.time() - t0 < 45, "not refused within its timeout"


def test_a_plain_tcp_client_cannot_use_the_tls_scheduler(tls_cluster, certs, tmp_path):
    tcp = tls_cluster.scheduler_address.replace("tls://", "tcp://")
    t0 = time.time()
    with pytest.raises((OSError, TimeoutError)):  # TCP connects; Dask's handshake never completes
        distributed.Client(tcp, timeout=3, security=distributed.Security(require_encryption=False))
    assert time.time() - t0 < 30
    t0 = time.time()
    p = ct.cluster_cli("dask", str(ct.SMALL_SWEEP), "--scheduler", tcp, "--cache", str(tmp_path / "cache"),
                       "--wait-workers", "3", timeout=60)
    refused(p, t0, "cannot connect")
    assert not list((tmp_path / "cache").glob("*.exr"))


def test_a_client_certificate_of_another_ca_is_refused(tls_cluster, certs, tmp_path):
    t0 = time.time()
    p = ct.cluster_cli("dask", str(ct.SMALL_SWEEP), "--scheduler", tls_cluster.scheduler_address,
                       "--cache", str(tmp_path / "cache"), "--wait-workers", "3", *tls_args(certs, "stranger"),
                       timeout=60)
    refused(p, t0, "cannot connect")


def test_tls_options_that_do_not_fit_the_address_are_refused_before_any_work(certs, tmp_path):
    """No cluster needed: each is refused before planning (nothing in the cache) and before connecting."""
    cases = [(("--scheduler", "tcp://127.0.0.1:9", *tls_args(certs)), "must be tls://"),
             (("--scheduler", "tls://127.0.0.1:9"), "needs --tls-ca-file and --tls-cert"),
             (("--scheduler", "tls://127.0.0.1:9", "--tls-cert", str(certs["client"][0])), "needs both"),
             (("--scheduler", "tls://127.0.0.1:9", *tls_args(certs)[:2], "--tls-cert", str(tmp_path / "none.pem")),
              "cannot read")]
    for args, words in cases:
        t0 = time.time()
        p = ct.cluster_cli("dask", str(ct.SMALL_SWEEP), "--cache", str(tmp_path / "cache"), *args, timeout=60)
        refused(p, t0, words)
    assert not (tmp_path / "cache").exists()
