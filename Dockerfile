# One image for the hipwear API and its workers.
#   docker build -t hipwear .            (here: ../shared/tools/build-image TAG -- CMD...)
#   docker run -p 8000:8000 -e HIPWEAR_AUTH_TOKENS=<token> hipwear
#                                        -> `hipwear serve` (API + one worker, SQLite in /data);
#      it binds 0.0.0.0, so it refuses to start with auth off (HIPWEAR_ALLOW_INSECURE=true
#      overrides that, for a private network only)
#   docker run hipwear hipwear worker    -> a worker for HIPWEAR_QUEUE_URL / HIPWEAR_DATABASE_URL
# GPU workers: build with a CUDA runtime base, e.g.
#   --build-arg BASE=nvidia/cuda:12.4.1-runtime-ubuntu24.04 (Python 3.12), run with --gpus all and
#   HIPWEAR_ARCH=cuda (see compose.yaml).
ARG BASE=python:3.11-slim
FROM ${BASE}

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 VIRTUAL_ENV=/opt/venv PATH=/opt/venv/bin:$PATH

# python3 when the base has none (the debootstrap base), libX11 because Taichi's wheel links it.
RUN set -eux; \
    if ! command -v python3 >/dev/null 2>&1; then \
        apt-get update; \
        DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
            python3 python3-venv ca-certificates; \
    else \
        apt-get update; \
    fi; \
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends libx11-6; \
    rm -rf /var/lib/apt/lists/*; \
    python3 -m venv "$VIRTUAL_ENV"

WORKDIR /app
COPY pyproject.toml README.md* ./
COPY schemas ./schemas
COPY kernels ./kernels
COPY service ./service
COPY reports ./reports
# hipwear/ holds the package's own modules and links to the four folders above
COPY hipwear ./hipwear
# pip reads the host's CA from a build secret when one is given (build-image passes id=ca).
RUN --mount=type=secret,id=ca set -eux; \
    if [ -f /run/secrets/ca ]; then export PIP_CERT=/run/secrets/ca; fi; \
    [ -f README.md ] || echo "# hipwear" > README.md; \
    pip install ".[distributed]"

RUN useradd --create-home --uid 10001 hipwear && mkdir -p /data && chown hipwear /data
USER hipwear
# The solver's kernels compiled into Taichi's offline cache of this user at build time: a
# worker never ends cleanly, so without it every container's workers compile them at each
# start (hipwear/precompile.py; docs/tests.md, sixth round)
RUN python -m hipwear.precompile
# Any Host name: the container is reached by whatever name its operator gives it, and with
# HOST=0.0.0.0 serve refuses to start without AUTH_TOKENS, so DNS rebinding finds no open API.
ENV HIPWEAR_DATA_DIR=/data HIPWEAR_HOST=0.0.0.0 HIPWEAR_PORT=8000 HIPWEAR_ALLOWED_HOSTS=* \
    TI_CACHE_PATH=/home/hipwear/.cache/taichi
VOLUME ["/data"]
EXPOSE 8000

HEALTHCHECK --interval=15s --timeout=5s --start-period=30s --retries=3 \
    CMD python3 -c "import urllib.request,sys; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:8000/health', timeout=4).status == 200 else 1)"

# exec form: serve is PID 1 and gets docker's SIGTERM itself (running jobs go back to the queue)
CMD ["hipwear", "serve"]
