# hipwear on several containers: the API, scalable CPU workers, Redis (queue), PostgreSQL (store).
#   HIPWEAR_AUTH_TOKENS=<token> docker compose up --build --scale worker=4
#   curl localhost:8000/health; curl -H "Authorization: Bearer <token>" localhost:8000/jobs
# The API publishes port 8000, so compose refuses to start without HIPWEAR_AUTH_TOKENS.
# GPU workers (NVIDIA Container Toolkit on the host):
#   docker compose --profile gpu up --build gpu-worker
# The gpu-worker builds the same Dockerfile on a CUDA runtime base and runs with HIPWEAR_ARCH=cuda;
# a worker asked for cuda on a machine without it exits instead of silently falling back to cpu.
x-hipwear-env: &hipwear-env
  HIPWEAR_QUEUE_URL: redis://redis:6379/0
  HIPWEAR_DATABASE_URL: postgresql://hipwear:hipwear@postgres:5432/hipwear
  HIPWEAR_LEASE_S: "60"
  HIPWEAR_HEARTBEAT_S: "5"
  HIPWEAR_AUTH_TOKENS: ${HIPWEAR_AUTH_TOKENS:?set HIPWEAR_AUTH_TOKENS (comma-separated bearer tokens)}

services:
  api:
    build: .
    image: hipwear:latest
    command: ["hipwear", "api", "--host", "0.0.0.0", "--port", "8000"]
    environment: *hipwear-env
    ports: ["8000:8000"]
    depends_on:
      redis: {condition: service_healthy}
      postgres: {condition: service_healthy}
    restart: unless-stopped

  worker:
    image: hipwear:latest
    command: ["hipwear", "worker"]
    environment:
      <<: *hipwear-env
      HIPWEAR_WORKERS: "2"   # worker processes per container; scale containers with --scale
      HIPWEAR_ARCH: cpu
    depends_on:
      api: {condition: service_started}
    healthcheck:
      disable: true   # no HTTP server in a worker; the API's /health lists live workers
    restart: unless-stopped
    deploy:
      replicas: 2

  gpu-worker:
    profiles: ["gpu"]
    build:
      context: .
      args:
        BASE: nvidia/cuda:12.4.1-runtime-ubuntu24.04
    image: hipwear:cuda
    command: ["hipwear", "worker"]
    environment:
      <<: *hipwear-env
      HIPWEAR_WORKERS: "1"
      HIPWEAR_ARCH: cuda
    healthcheck:
      disable: true
    deploy:
      resources:
        reservations:
          devices:
            - driver: nvidia
              count: 1
              capabilities: [gpu]
    restart: unless-stopped

  redis:
    image: redis:7-alpine
    command: ["redis-server", "--appendonly", "yes"]   # queued tasks survive a Redis restart
    volumes: ["redis-data:/data"]
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      retries: 10

  postgres:
    image: postgres:16-alpine
    environment:
      POSTGRES_USER: hipwear
      POSTGRES_PASSWORD: hipwear
      POSTGRES_DB: hipwear
    volumes: ["pg-data:/var/lib/postgresql/data"]
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U hipwear"]
      interval: 5s
      retries: 10

volumes:
  redis-data:
  pg-data:
