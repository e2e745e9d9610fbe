# Prometheus for docker/compose.yaml: scrapes the hoidini service's /metrics (docs/http-api.md,
# "Metrics") and evaluates the alert rules beside this file. The scrape sends the server's API key,
# read from the compose secret that also gives the server its key.
# tests/docker/test_prometheus_files.py checks it with `promtool check config`.
global:
  scrape_interval: 15s
  evaluation_interval: 15s

rule_files:
  - alerts.yml

scrape_configs:
  - job_name: hoidini
    metrics_path: /metrics
    authorization:
      type: Bearer
      credentials_file: /run/secrets/hoidini_api_key
    static_configs:
      - targets: ["hoidini:8080"]
