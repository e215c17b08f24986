"""TLS for the Dask path: the client's side of a scheduler started with --protocol tls (docs/distributed.md).

Dask's comms carry pickles, and whoever can submit to a scheduler runs code as
the workers' user; over plain tcp:// anyone who reaches the port can. With
TLS, Dask's contexts require a certificate on both ends, signed by the
cluster's CA (distributed.security.Security: verify_mode CERT_REQUIRED), so
only holders of such a certificate can connect, and the traffic is encrypted.
The options are named as in `dask scheduler` / `dask worker` (--tls-ca-file,
--tls-cert, --tls-key); they fill Security's tls_ca_file, tls_client_cert and
tls_client_key, with require_encryption=True so nothing falls back to tcp://.
"""
from __future__ import annotations

import os

from .plans import ClusterError


def security(scheduler: str, ca_file: str | None, cert: str | None, key: str | None):
    """(Security or None, scheduler address). None: no TLS option given, Dask's own configuration
    (distributed.comm.tls.*, DASK_DISTRIBUTED__COMM__TLS__...) applies, as before."""
    scheme = scheduler.split("://", 1)[0] if "://" in scheduler else None
    if not (ca_file or cert or key):
        if scheme == "tls":
            import dask
            if not (dask.config.get("distributed.comm.tls.ca-file", None)
                    and dask.config.get("distributed.comm.tls.client.cert", None)):
                raise ClusterError(f"--scheduler {scheduler}: a tls:// scheduler needs --tls-ca-file and --tls-cert "
                                   "(and --tls-key unless the key is in the certificate file)")
        return None, scheduler
    if not (ca_file and cert):
        raise ClusterError("TLS needs both --tls-ca-file (the cluster's CA) and --tls-cert (this client's "
                           "certificate, signed by that CA); --tls-key unless the key is in the certificate file")
    for opt, path in (("--tls-ca-file", ca_file), ("--tls-cert", cert), ("--tls-key", key)):
        if path is not None and not os.access(path, os.R_OK):
            raise ClusterError(f"{opt} {path}: cannot read")
    if scheme is None:
        scheduler = "tls://" + scheduler  # Dask's default scheme is tcp://
    elif scheme != "tls":
        raise ClusterError(f"--scheduler {scheduler}: with the TLS options the address must be tls://HOST:PORT")
    from distributed import Security
    kw = {"tls_ca_file": os.path.abspath(ca_file), "tls_client_cert": os.path.abspath(cert)}
    if key:
        kw["tls_client_key"] = os.path.abspath(key)
    return Security(require_encryption=True, **kw), scheduler
