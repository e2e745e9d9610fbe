# Alert rules of hoidini-server (docs/deploy.md, "Alerts"), on the metrics of docs/http-api.md.
# tests/docker/test_prometheus_files.py runs `promtool check rules` on this file and
# `promtool test rules` on tests/docker/alerts.test.yml, which fires and clears each alert.
groups:
  - name: hoidini
    rules:
      - alert: HoidiniDown
        expr: up{job="hoidini"} == 0
        for: 1m
        labels:
          severity: critical
        annotations:
          summary: "hoidini-server {{ $labels.instance }} is down"
          description: "Prometheus has not been able to scrape {{ $labels.instance }} for 1 minute."

      - alert: HoidiniNotReady
        expr: hoidini_ready{job="hoidini"} == 0
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "hoidini-server {{ $labels.instance }} takes no jobs"
          description: "/readyz has not been 200 for 5 minutes: the model did not load, or a drain is stuck."

      - alert: HoidiniJobsFailing
        # FAILED is the server's fault (an error, a deadline); refused submissions are not jobs.
        expr: |
          sum by (job, instance) (increase(hoidini_jobs_finished_total{job="hoidini", state="FAILED"}[15m]))
            / sum by (job, instance) (increase(hoidini_jobs_finished_total{job="hoidini"}[15m]))
            > 0.1
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "hoidini-server {{ $labels.instance }}: {{ $value | humanizePercentage }} of jobs fail"
          description: "More than 10% of the jobs that ended in the last 15 minutes FAILED; the jobs' error field and the server log say why."

      - alert: HoidiniQueueSaturated
        expr: hoidini_queue_depth{job="hoidini"} / hoidini_queue_capacity{job="hoidini"} >= 0.8
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "hoidini-server {{ $labels.instance }}: the queue is {{ $value | humanizePercentage }} full"
          description: "The queue has been at least 80% full for 10 minutes: add workers or instances (docs/deploy.md, \"Scaling\")."

      - alert: HoidiniQueueFull
        expr: increase(hoidini_jobs_rejected_total{job="hoidini", reason="QUEUE_FULL"}[5m]) > 0
        labels:
          severity: critical
        annotations:
          summary: "hoidini-server {{ $labels.instance }} refuses jobs: the queue is full"
          description: "{{ $value | humanize }} submissions got 429 QUEUE_FULL in the last 5 minutes."
