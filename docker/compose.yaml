# hoidini-server with its monitoring: the service (built from docker/Dockerfile), Prometheus
# scraping it with the alert rules of docker/prometheus/, and Grafana with the provisioned
# "hoidini-server" dashboard (docker/grafana/). docs/deploy.md, "Compose", walks through it:
#
#   install -d -m 0700 docker/secrets && openssl rand -hex 32 > docker/secrets/hoidini_api_key
#   chmod 0644 docker/secrets/hoidini_api_key      # the containers' users read it
#   docker compose -f docker/compose.yaml up -d --build
#
# The API answers on http://127.0.0.1:8080, Prometheus on :9090 and Grafana on :3000, all on the
# host's loopback only: the server speaks plain HTTP (put a TLS proxy in front to expose it).
# Variables from the environment or docker/.env: HOIDINI_WORKERS, HOIDINI_THREADS_PER_JOB,
# HOIDINI_QUEUE_CAPACITY (the other HOIDINI_* settings go into `environment` below).
services:
  hoidini:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: hoidini-server:latest
    environment:
      HOIDINI_API_KEY_FILE: /run/secrets/hoidini_api_key
      HOIDINI_WORKERS: ${HOIDINI_WORKERS:-1}
      HOIDINI_THREADS_PER_JOB: ${HOIDINI_THREADS_PER_JOB:-}
      HOIDINI_QUEUE_CAPACITY: ${HOIDINI_QUEUE_CAPACITY:-16}
    secrets:
      - hoidini_api_key
    volumes:
      - hoidini-data:/data
    ports:
      - "127.0.0.1:8080:8080"
    # Running jobs get 25 s (HOIDINI_SHUTDOWN_GRACE) to finish after SIGTERM.
    stop_grace_period: 35s
    restart: unless-stopped

  prometheus:
    image: docker.io/prom/prometheus:v2.53.0
    command:
      - --config.file=/etc/prometheus/prometheus.yml
      - --storage.tsdb.path=/prometheus
      - --storage.tsdb.retention.time=30d
    volumes:
      - ./prometheus:/etc/prometheus:ro
      - prometheus-data:/prometheus
    secrets:
      - hoidini_api_key
    ports:
      - "127.0.0.1:9090:9090"
    depends_on:
      - hoidini
    restart: unless-stopped

  grafana:
    image: docker.io/grafana/grafana-oss:10.4.2
    volumes:
      - ./grafana/provisioning:/etc/grafana/provisioning:ro
      - ./grafana/dashboards:/etc/grafana/dashboards:ro
      - grafana-data:/var/lib/grafana
    ports:
      - "127.0.0.1:3000:3000"
    depends_on:
      - prometheus
    restart: unless-stopped

secrets:
  hoidini_api_key:
    file: ./secrets/hoidini_api_key

volumes:
  hoidini-data:
  prometheus-data:
  grafana-data:
