"""TLS for the Dask cluster: who may run code on our workers.

A Dask scheduler runs whatever any client that reaches it sends. With TLS (Dask's
``Security``, ``require_encryption``) only a party holding a certificate signed by the
cluster's own CA can connect, as client, worker or scheduler: :func:`make_certs` makes that
CA and one certificate for the cluster's machines (``csgbench cluster certs``), and the
folder is what ``--tls DIR`` names on the scheduler, the workers and the client.

The client side reads the folder from ``--tls`` (or ``$CSGBENCH_TLS``, which the CLI sets so
that every sweep's Dask executor uses it).
"""
from __future__ import annotations

import ipaddress
import os
import shutil
import subprocess
from pathlib import Path

__all__ = ["TLS_ENV", "make_certs", "security", "security_from_env", "add_tls_option",
           "use_tls", "CA", "CERT", "KEY"]

TLS_ENV = "CSGBENCH_TLS"
CA, CA_KEY, CERT, KEY = "ca.pem", "ca-key.pem", "node.pem", "node-key.pem"


def _openssl(*args: str, cwd: Path) -> None:
    exe = shutil.which("openssl")
    if exe is None:
        raise RuntimeError("openssl is not installed (apt-get install openssl)")
    p = subprocess.run([exe, *args], cwd=cwd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"openssl {args[0]} failed: {p.stderr.strip()[-300:]}")


def make_certs(folder: str | os.PathLike, hosts: list[str] = (), days: int = 365) -> Path:
    """A CA and one certificate (with its key) signed by it, valid for ``hosts`` (names or
    addresses) and the loopback, in ``folder``. The keys are readable by the owner only: copy
    the folder to each machine of the cluster over a channel you trust."""
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    names = ["localhost", "127.0.0.1", *hosts]
    san = []
    for h in dict.fromkeys(names):
        try:
            ipaddress.ip_address(h)
            san.append(f"IP:{h}")
        except ValueError:
            san.append(f"DNS:{h}")
    _openssl("req", "-x509", "-newkey", "rsa:3072", "-nodes", "-keyout", CA_KEY, "-out", CA,
             "-days", str(days), "-subj", "/CN=csgbench cluster CA", cwd=d)
    _openssl("req", "-newkey", "rsa:3072", "-nodes", "-keyout", KEY, "-out", "node.csr",
             "-subj", "/CN=csgbench node", cwd=d)
    (d / "node.ext").write_text("subjectAltName=" + ",".join(san) + "\n"
                                "extendedKeyUsage=serverAuth,clientAuth\n")
    _openssl("x509", "-req", "-in", "node.csr", "-CA", CA, "-CAkey", CA_KEY, "-CAcreateserial",
             "-out", CERT, "-days", str(days), "-extfile", "node.ext", cwd=d)
    for f in ("node.csr", "node.ext", "ca.srl"):
        (d / f).unlink(missing_ok=True)
    for f in (CA_KEY, KEY):
        os.chmod(d / f, 0o600)
    return d


def security(folder: str | os.PathLike):
    """Dask's ``Security`` for scheduler, workers and client from a :func:`make_certs` folder:
    every connection encrypted and authenticated by the cluster's CA."""
    from distributed.security import Security
    d = Path(folder)
    missing = [f for f in (CA, CERT, KEY) if not (d / f).is_file()]
    if missing:
        raise ValueError(f"--tls {str(d)!r}: missing {', '.join(missing)} "
                         "(make them with: csgbench cluster certs --out DIR)")
    ca, cert, key = str(d / CA), str(d / CERT), str(d / KEY)
    return Security(tls_ca_file=ca, tls_client_cert=cert, tls_client_key=key,
                    tls_scheduler_cert=cert, tls_scheduler_key=key,
                    tls_worker_cert=cert, tls_worker_key=key, require_encryption=True)


def security_from_env():
    """:func:`security` of ``$CSGBENCH_TLS``, or None when it is not set."""
    folder = os.environ.get(TLS_ENV)
    return security(folder) if folder else None


def add_tls_option(p) -> None:
    """The ``--tls DIR`` option of a command that may use a Dask executor."""
    p.add_argument("--tls", default=None, type=Path, metavar="DIR",
                   help="connect to a tls:// Dask scheduler with the certificates of "
                        "`csgbench cluster certs`")


def use_tls(args) -> None:
    """``--tls DIR``: checked now, then used by every Dask executor of the command."""
    if getattr(args, "tls", None):
        from .selection import UsageError
        try:
            security(args.tls)
        except (ValueError, ImportError) as exc:
            raise UsageError(str(exc)) from None
        os.environ[TLS_ENV] = str(args.tls.resolve())
