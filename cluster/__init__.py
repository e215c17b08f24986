"""Run compare's jobs on a distributed engine someone already runs (docs/distributed.md).

compare splits a sweep into a plan of independent jobs (`compare plan`), each
of which writes one file of the shared result cache (`compare run-job`), and
builds the results table from the cache alone (`compare collect`). This
package only hands those jobs to an engine:

  python -m cluster dask  PLAN_OR_SWEEP --scheduler tls://HOST:PORT --tls-ca-file CA --tls-cert CERT --cache DIR
  python -m cluster slurm PLAN_OR_SWEEP --cache DIR --out job.sh

Modules: plans (planning, the compare binary, which jobs are missing),
jobs (the worker-side call of `compare run-job`), dask_executor, tls (the
Dask client's TLS options), slurm, bench (the local-vs-Dask wall-time measurement).
"""
