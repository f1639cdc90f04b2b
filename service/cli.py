"""The ``squeal`` command: serve the API, or predict a case from the command line.

Every failure ends with one line on stderr and a non-zero status, never a traceback: 2 for
bad input (a missing or unreadable file, JSON that does not parse, a case the model refuses),
1 for a simulation that failed, 3 for a service that cannot be reached or a wait that ran out,
4 for a server that cannot start (its data directory is served already, or its port taken).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from service.settings import get_settings

#: Exit statuses.
BAD_INPUT, JOB_FAILED, UNREACHABLE, SERVE_REFUSED = 2, 1, 3, 4


class CliError(Exception):
    """A failure the command reports in one line, with its exit status."""

    def __init__(self, message: str, status: int = BAD_INPUT) -> None:
        super().__init__(message)
        self.status = status


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def apply_overrides(case: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``dotted.path=value`` overrides (values parsed as JSON, else kept as text)."""
    for item in overrides:
        path, sep, raw = item.partition("=")
        if not sep or not path:
            raise CliError(f"--set wants PATH=VALUE, got {item!r}")
        node = case
        *heads, leaf = path.split(".")
        for h in heads:
            child = node.setdefault(h, {})
            if not isinstance(child, dict):
                raise CliError(f"--set {path}: {h} is not an object")
            node = child
        node[leaf] = _parse_value(raw)
    return case


def read_case(args: argparse.Namespace) -> dict[str, Any]:
    """The case from the file, else stdin (only with ``-``, or when neither a file nor
    ``--preset`` nor ``--set`` says what the case is), then ``--preset`` and ``--set``."""
    from_stdin = args.file == "-" or (args.file is None and not args.preset and not args.set)
    if from_stdin and args.file is None and sys.stdin.isatty():
        raise CliError("no case: give a case file, '-' for stdin, --preset or --set")
    where = "stdin" if from_stdin else args.file
    try:
        if from_stdin:
            text = sys.stdin.read()
        elif args.file is not None:
            with open(args.file, encoding="utf-8") as fh:
                text = fh.read()
        else:
            text = ""
        case = json.loads(text) if text.strip() else {}
    except OSError as exc:
        raise CliError(f"cannot read {where}: {exc.strerror or exc}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CliError(f"{where} is not a JSON case: {exc}") from None
    if not isinstance(case, dict):
        raise CliError(f"{where}: the case must be a JSON object")
    if args.preset:
        case["preset"] = args.preset
    return apply_overrides(case, args.set or [])


def _predict(args: argparse.Namespace) -> int:
    from service.batch_answers import answer_one
    from service.problems import ProblemError
    from service.responses import encode

    if args.csv or args.ndjson:
        return _predict_stream(args)
    body = json.dumps(read_case(args)).encode()
    try:
        result = answer_one(body)
    except ProblemError as exc:
        raise CliError(exc.detail) from None
    print(json.dumps(json.loads(encode(result)), indent=2))
    return 0


#: Bytes read from a stream's file at a time.
_STREAM_CHUNK = 1 << 20


def _predict_stream(args: argparse.Namespace) -> int:
    """``--csv FILE`` / ``--ndjson FILE``: the stream's answer on stdout, as /predict/stream
    gives it, block by block ('-' reads stdin)."""
    from service import allocator
    from service.prediction_stream import PredictionStream, stream_lines
    from service.problems import ProblemError

    allocator.tune_memory_allocator()  # as the service runs: a network is its batches
    allocator.tune_garbage_collector()

    if args.file or args.preset or args.set:
        raise CliError("--csv and --ndjson take the cases from their file alone")
    path = args.csv or args.ndjson
    stream = PredictionStream(csv=bool(args.csv), include_inputs=args.inputs)
    source = sys.stdin.buffer if path == "-" else _open(path)
    out = sys.stdout.buffer
    written = False
    try:
        for part in stream_lines(stream, iter(lambda: source.read(_STREAM_CHUNK), b"")):
            out.write(part)
            written = True
    except ProblemError as exc:
        if not written:
            raise CliError(exc.detail) from None
        out.write(stream.problem_row(exc))  # as the endpoint ends a stream broken late
        out.flush()
        return BAD_INPUT
    finally:
        if source is not sys.stdin.buffer:
            source.close()
    out.flush()
    if not written:
        raise CliError(f"{path}: the stream holds no case")
    return 0


def _open(path: str) -> Any:
    try:
        return open(path, "rb")
    except OSError as exc:
        raise CliError(f"{path}: {exc.strerror}") from None


def _serve(args: argparse.Namespace) -> int:
    """The API and the simulation workers: one command, nothing else to start; with
    ``--workers 0`` the API alone (its jobs run by ``squeal worker`` processes anywhere that
    reach the same queue and store).

    In this order, so that a start that cannot serve touches nothing: the data directory's
    lock (all-in-one only: one such server a data directory), the listening socket, the store
    (migrated) and the queue, the jobs of a server killed before queued again, the workers
    and the API.
    """
    import math
    import multiprocessing

    import uvicorn

    from service import logs
    from service.http_server import http_protocol
    from service.jobs.huey_app import job_queue
    from service.jobs.worker_process import load_kernels

    settings = get_settings()
    workers = args.workers if args.workers is not None else settings.workers
    lock = _own_data_directory(settings.data_dir) if workers else None
    host = args.host or settings.host
    port = args.port if args.port is not None else settings.port
    sock = _listen(host, port)
    log_config = logs.configure(settings.log_format, args.log_level)
    requeued = _open_store()
    if requeued:
        print(f"squeal: {requeued} interrupted or lost job(s) queued again", file=sys.stderr)
    # The analytical kernels loaded before the first request (the engine's, which starts a
    # thread pool, only after the fork, at the first ?amplitude=simulate).
    load_kernels(engine=False)
    consumer = None
    if workers:
        consumer = multiprocessing.get_context("fork").Process(
            target=_workers, args=(job_queue().huey, workers, sock), name="squeal-workers"
        )
        consumer.start()
    try:
        config = uvicorn.Config(
            "service.main:app",
            log_level=args.log_level,
            log_config=log_config,
            timeout_keep_alive=math.ceil(settings.keep_alive_timeout),
            http=http_protocol(settings.header_timeout),
        )
        uvicorn.Server(config).run(sockets=[sock])
    finally:
        if consumer is not None:
            consumer.terminate()
            consumer.join(10)
            if consumer.is_alive():
                consumer.kill()
        if lock is not None:
            lock.close()
    return 0


def _open_store() -> int:
    """The store opened (its schema migrated) and the queue reached, expired jobs deleted, and
    what lapsed or got lost queued again; how many were. CliError if either cannot be
    reached."""
    import time

    from service.jobs.huey_app import queue_depth
    from service.jobs.leases import reap
    from service.jobs.store import job_store

    settings = get_settings()
    try:
        store = job_store()
        queue_depth()
    except ValueError as exc:  # a URL of no known storage
        raise CliError(str(exc), SERVE_REFUSED) from None
    except Exception as exc:
        raise CliError(
            f"cannot reach the job store or queue: {type(exc).__name__}: {exc}", SERVE_REFUSED
        ) from None
    store.purge_finished(time.time() - settings.job_retention)
    reaped = reap(store)
    return len(reaped.requeued) + len(reaped.strays)


def _worker(args: argparse.Namespace) -> int:
    """Simulation workers alone, on any host that reaches the queue and the store."""
    from service import logs
    from service.jobs.huey_app import job_queue
    from service.jobs.worker_process import run_consumer

    settings = get_settings()
    concurrency = args.concurrency if args.concurrency is not None else settings.workers
    if concurrency < 1:
        raise CliError("--concurrency wants at least 1 worker process")
    logs.configure(settings.log_format, args.log_level)
    _open_store()
    run_consumer(job_queue().huey, concurrency, tied_to_parent=False)
    return 0


def _warmup(args: argparse.Namespace) -> int:
    """Compile the kernels into their on-disk cache, so that no start and no first job waits
    for the compiler (make serve, make test and the Dockerfile run it after installing); the
    caches of earlier versions of the sources are removed."""
    from domain import CACHE_DIRECTORY, prune_caches
    from service.jobs.worker_process import load_kernels

    print(f"squeal: kernels compiled or loaded in {load_kernels():.1f} s", file=sys.stderr)
    removed = prune_caches()
    print(
        f"squeal: kernel cache {CACHE_DIRECTORY}; {len(removed)} older cache(s) removed",
        file=sys.stderr,
    )
    return 0


def _workers(huey: Any, workers: int, listening: Any) -> None:
    """The consumer's process: without the API's socket, which a worker holding it would keep
    bound (and accepting into a queue nobody reads) after the API had ended."""
    from service.jobs.worker_process import run_consumer

    listening.close()
    run_consumer(huey, workers, tied_to_parent=True)


def _own_data_directory(data_dir: Any) -> Any:
    """An exclusive lock on the data directory for this process's lifetime (the workers it
    forks share it); CliError if another server holds it."""
    import fcntl
    import os
    from pathlib import Path

    path = Path(data_dir)
    try:
        path.mkdir(parents=True, exist_ok=True)
        handle = open(path / "squeal.lock", "a+")  # noqa: SIM115  # held until the server ends
    except OSError as exc:
        raise CliError(
            f"cannot use the data directory {path}: {exc.strerror or exc}", SERVE_REFUSED
        ) from None
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        holder = handle.read().strip() or "another process"
        handle.close()
        raise CliError(
            f"the data directory {path} is already served (by pid {holder}); give each server "
            "its own SQUEAL_DATA_DIR",
            SERVE_REFUSED,
        ) from None
    handle.seek(0)
    handle.truncate()
    handle.write(str(os.getpid()))
    handle.flush()
    return handle


def _listen(host: str, port: int) -> Any:
    """The API's listening socket, bound before anything else starts."""
    import socket

    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    # IPPROTO_TCP named: asyncio sets TCP_NODELAY on accepted connections only for sockets
    # that say so, and without it every answer waits some 40 ms for a delayed ACK.
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise CliError(f"cannot listen on {host}:{port}: {exc.strerror}", SERVE_REFUSED) from None
    sock.listen(2048)
    sock.set_inheritable(True)
    return sock


def _simulate(args: argparse.Namespace) -> int:
    """Submit a case to a running service, wait for it, print the result."""
    import os
    import time

    import httpx

    case = read_case(args)
    simulation: dict[str, Any] = dict(case.pop("simulation", {}) or {})
    for key in ("duration", "initial_velocity", "sample_rate", "max_points"):
        value = getattr(args, key)
        if value is not None:
            simulation[key] = value
    if simulation:
        case["simulation"] = simulation
    api_key = args.api_key or os.environ.get("SQUEAL_API_KEY")
    headers = {"Authorization": f"Bearer {api_key}"} if api_key else {}
    try:
        with httpx.Client(base_url=args.url, timeout=30, headers=headers) as client:
            r = client.post("/simulate", json=case)
            if r.status_code != 202:
                # The case refused is bad input; a key refused, a full queue, a fault: the
                # service could not take the job.
                bad_case = r.status_code in (400, 404, 413, 415, 422)
                raise CliError(_problem_line(r), BAD_INPUT if bad_case else UNREACHABLE)
            job = r.json()
            if args.no_wait:
                print(job["id"])
                return 0
            deadline = time.monotonic() + args.timeout
            while job["status"] in ("queued", "running"):
                if time.monotonic() > deadline:
                    raise CliError(f"job {job['id']} still {job['status']}", UNREACHABLE)
                time.sleep(float(r.headers.get("retry-after", 1)) / 4)
                r = client.get(f"/simulate/{job['id']}")
                if r.status_code != 200:
                    raise CliError(_problem_line(r), UNREACHABLE)
                job = r.json()
    except httpx.HTTPError as exc:
        raise CliError(f"no answer from {args.url}: {exc}", UNREACHABLE) from None
    if not args.history and job.get("result"):
        job["result"].pop("history", None)
    print(json.dumps(job, indent=2))
    return 0 if job["status"] == "succeeded" else JOB_FAILED


def _problem_line(response: Any) -> str:
    """One line of a problem answer: its detail, else its status and text."""
    try:
        detail = response.json().get("detail")
    except ValueError:
        detail = None
    return f"{response.status_code}: {detail or response.text.strip()[:200]}"


def _case_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "file",
        nargs="?",
        help="case JSON file; '-' reads stdin, as does no file without --preset or --set",
    )
    p.add_argument("--preset", help="start from a built-in parameter set")
    p.add_argument(
        "--set",
        action="append",
        metavar="PATH=VALUE",
        help="override a field, e.g. --set contact.angle=0.16 (repeatable)",
    )


def _check_worker(args: argparse.Namespace) -> int:
    """Exit 0 while a worker supervisor of this machine beats in the store (a container's
    health check), else 1 with one line saying why."""
    import time

    from service.jobs.leases import live, node
    from service.jobs.store import job_store

    try:
        workers = live(job_store().workers(), time.time())
    except Exception as exc:
        raise CliError(f"the job store did not answer: {type(exc).__name__}", JOB_FAILED) from None
    mine = [w for w in workers if w.host == node()]
    if not mine:
        raise CliError(f"no live worker of {node()} in the store", JOB_FAILED)
    if all(w.ready_at is None for w in mine):
        raise CliError(f"the workers of {node()} are still loading their kernel", JOB_FAILED)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="squeal", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    serve = sub.add_parser("serve", help="start the REST service")
    serve.add_argument("--host")
    serve.add_argument("--port", type=int)
    serve.add_argument(
        "--workers",
        type=int,
        help="simulation worker processes (default SQUEAL_WORKERS, the cores; 0: the API "
        "alone, its jobs run by `squeal worker`)",
    )
    serve.add_argument("--log-level", default="info")
    serve.set_defaults(func=_serve)
    worker = sub.add_parser(
        "worker", help="run simulation workers only, for the queue and store configured"
    )
    worker.add_argument(
        "--concurrency", type=int, help="worker processes (default SQUEAL_WORKERS, the cores)"
    )
    worker.add_argument("--log-level", default="info")
    worker.set_defaults(func=_worker)
    check = sub.add_parser(
        "check-worker",
        help="exit 0 while a worker of this machine beats in the store (a health check)",
    )
    check.set_defaults(func=_check_worker)
    warmup = sub.add_parser("warmup", help="compile the kernels into their on-disk cache")
    warmup.set_defaults(func=_warmup)
    predict = sub.add_parser(
        "predict",
        help="predict one case and print it as JSON, or a stream of cases (--csv, --ndjson)",
    )
    _case_arguments(predict)
    given = predict.add_mutually_exclusive_group()
    given.add_argument(
        "--csv", metavar="FILE", help="a CSV of cases (as /predict/stream), answered on stdout"
    )
    given.add_argument(
        "--ndjson", metavar="FILE", help="NDJSON cases, one per line, answered on stdout"
    )
    predict.add_argument(
        "--inputs", action="store_true", help="with --csv/--ndjson: each answer's resolved inputs"
    )
    predict.set_defaults(func=_predict)
    simulate = sub.add_parser("simulate", help="run a simulation job on a service and print it")
    _case_arguments(simulate)
    simulate.add_argument("--url", default=f"http://{get_settings().host}:{get_settings().port}")
    simulate.add_argument("--duration", type=float, help="physical time [s]")
    simulate.add_argument("--initial-velocity", type=float, help="[m/s]")
    simulate.add_argument("--sample-rate", type=float, help="[Hz]")
    simulate.add_argument("--max-points", type=int, help="history points")
    simulate.add_argument(
        "--api-key", help="the service's API key (default: the SQUEAL_API_KEY variable)"
    )
    simulate.add_argument("--no-wait", action="store_true", help="print the job id and exit")
    simulate.add_argument("--history", action="store_true", help="include the history")
    simulate.add_argument("--timeout", type=float, default=600, help="seconds to wait")
    simulate.set_defaults(func=_simulate)
    return parser


def main(argv: list[str] | None = None) -> int:
    from pydantic import ValidationError

    try:
        args = build_parser().parse_args(argv)  # the parser reads the settings' defaults
        code: int = args.func(args)
    except CliError as exc:
        print(f"squeal: {exc}", file=sys.stderr)
        return exc.status
    except ValidationError as exc:  # a SQUEAL_* setting out of its range
        first = exc.errors()[0]
        name = "SQUEAL_" + ".".join(str(p) for p in first["loc"]).upper()
        print(f"squeal: setting {name}: {first['msg']}", file=sys.stderr)
        return BAD_INPUT
    return code


if __name__ == "__main__":
    sys.exit(main())
