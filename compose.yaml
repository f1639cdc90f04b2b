# The service on several machines' worth of processes: two API replicas, two worker hosts,
# the queue on Redis and the job store on PostgreSQL. Every squeal container runs the same
# image (the Dockerfile beside this file) in the role its command names.
#   docker compose up --build        then   curl localhost:8001/ready
# A load balancer in front of api-1 and api-2 (ports 8001, 8002) sends any request to
# either: the API keeps nothing of its own.
name: squeal

x-squeal: &squeal
  build: .
  image: squeal:latest
  restart: unless-stopped
  environment:
    SQUEAL_QUEUE_URL: redis://redis:6379/0
    SQUEAL_STORE_URL: postgresql://squeal:squeal@postgres:5432/squeal
    SQUEAL_LOG_FORMAT: json
  depends_on:
    redis:
      condition: service_healthy
    postgres:
      condition: service_healthy

x-api-health: &api-health
  test: ["CMD", "python", "-c", "import urllib.request as u; u.urlopen('http://127.0.0.1:8000/health', timeout=2)"]
  interval: 10s
  timeout: 3s
  retries: 3
  start_period: 20s

x-worker-health: &worker-health
  # The worker's supervisor beats in the store: healthy while its beat is fresh.
  test: ["CMD", "squeal", "check-worker"]
  interval: 15s
  timeout: 10s
  retries: 3
  start_period: 60s

services:
  api-1:
    <<: *squeal
    command: ["squeal", "serve", "--workers", "0"]
    ports: ["8001:8000"]
    healthcheck: *api-health

  api-2:
    <<: *squeal
    command: ["squeal", "serve", "--workers", "0"]
    ports: ["8002:8000"]
    healthcheck: *api-health

  worker-1:
    <<: *squeal
    command: ["squeal", "worker", "--concurrency", "2"]
    hostname: worker-1
    healthcheck: *worker-health

  worker-2:
    <<: *squeal
    command: ["squeal", "worker", "--concurrency", "2"]
    hostname: worker-2
    healthcheck: *worker-health

  redis:
    image: redis:7
    command: ["redis-server", "--save", "", "--appendonly", "no"]
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10

  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: squeal
      POSTGRES_PASSWORD: squeal
      POSTGRES_DB: squeal
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "squeal", "-d", "squeal"]
      interval: 5s
      timeout: 3s
      retries: 10

volumes:
  postgres-data:
