# The squeal service. Build: docker build -t squeal .   Run: docker run -p 8000:8000 squeal
# One image, three roles by its command: `squeal serve` (API and workers, the embedded SQLite
# queue and store in /data: the default), `squeal serve --workers 0` (an API replica) and
# `squeal worker` (a worker host); the replicas and workers meet through SQUEAL_QUEUE_URL and
# SQUEAL_STORE_URL (compose.yaml).
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    SQUEAL_HOST=0.0.0.0 \
    SQUEAL_PORT=8000 \
    SQUEAL_DATA_DIR=/data \
    NUMBA_CACHE_DIR=/opt/numba-cache

WORKDIR /app
COPY pyproject.toml README.md ./
COPY domain ./domain
COPY service ./service
COPY tools ./tools
# The kernels compiled into the image: a container is ready in seconds, not after a compile.
# The cache belongs to the service's user: numba uses a cache directory only where it can
# write, and would otherwise compile afresh into the user's home at every start.
RUN pip install --no-cache-dir . && squeal warmup \
    && useradd --create-home squeal && mkdir -p /data && chown squeal /data \
    && chown -R squeal /opt/numba-cache
USER squeal
VOLUME ["/data"]
EXPOSE 8000
# The API's; a worker container's is `squeal check-worker` (compose.yaml).
HEALTHCHECK --interval=30s --timeout=3s CMD python -c "import urllib.request as u; u.urlopen('http://127.0.0.1:8000/health')"
CMD ["squeal", "serve"]
