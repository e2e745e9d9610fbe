# Unit tests of docker/prometheus/alerts.yml: `promtool test rules tests/docker/alerts.test.yml`
# (run by test_prometheus_files.py). Each alert fires on a made-up series and stays silent before
# its `for` has passed, or on a healthy instance beside it.
rule_files:
  - ../../docker/prometheus/alerts.yml

evaluation_interval: 1m

tests:
  - name: a target that stops answering is down after a minute
    interval: 1m
    input_series:
      - series: 'up{job="hoidini", instance="a:8080"}'
        values: '1 1 0 0 0 0'
      - series: 'up{job="hoidini", instance="b:8080"}'
        values: '1 1 1 1 1 1'
    alert_rule_test:
      - eval_time: 2m
        alertname: HoidiniDown
        exp_alerts: []
      - eval_time: 3m
        alertname: HoidiniDown
        exp_alerts:
          - exp_labels: {severity: critical, job: hoidini, instance: "a:8080"}
            exp_annotations:
              summary: "hoidini-server a:8080 is down"
              description: "Prometheus has not been able to scrape a:8080 for 1 minute."

  - name: a server that stays unready
    interval: 1m
    input_series:
      - series: 'hoidini_ready{job="hoidini", instance="a:8080"}'
        values: '1 0x7'
    alert_rule_test:
      - eval_time: 5m
        alertname: HoidiniNotReady
        exp_alerts: []
      - eval_time: 6m
        alertname: HoidiniNotReady
        exp_alerts:
          - exp_labels: {severity: warning, job: hoidini, instance: "a:8080"}
            exp_annotations:
              summary: "hoidini-server a:8080 takes no jobs"
              description: "/readyz has not been 200 for 5 minutes: the model did not load, or a drain is stuck."

  - name: one job in five failing fires; no failures does not
    interval: 1m
    input_series:
      - series: 'hoidini_jobs_finished_total{job="hoidini", instance="a:8080", state="FAILED"}'
        values: '0+1x30'
      - series: 'hoidini_jobs_finished_total{job="hoidini", instance="a:8080", state="SUCCEEDED"}'
        values: '0+4x30'
      - series: 'hoidini_jobs_finished_total{job="hoidini", instance="a:8080", state="CANCELLED"}'
        values: '0x30'
      - series: 'hoidini_jobs_finished_total{job="hoidini", instance="b:8080", state="FAILED"}'
        values: '0x30'
      - series: 'hoidini_jobs_finished_total{job="hoidini", instance="b:8080", state="SUCCEEDED"}'
        values: '0+5x30'
    alert_rule_test:
      - eval_time: 3m
        alertname: HoidiniJobsFailing
        exp_alerts: []
      - eval_time: 20m
        alertname: HoidiniJobsFailing
        exp_alerts:
          - exp_labels: {severity: warning, job: hoidini, instance: "a:8080"}
            exp_annotations:
              summary: "hoidini-server a:8080: 20% of jobs fail"
              description: "More than 10% of the jobs that ended in the last 15 minutes FAILED; the jobs' error field and the server log say why."

  - name: a queue at 13 of 16 for ten minutes is saturated; one at 12 of 16 is not
    interval: 1m
    input_series:
      - series: 'hoidini_queue_depth{job="hoidini", instance="a:8080"}'
        values: '13x20'
      - series: 'hoidini_queue_capacity{job="hoidini", instance="a:8080"}'
        values: '16x20'
      - series: 'hoidini_queue_depth{job="hoidini", instance="b:8080"}'
        values: '12x20'
      - series: 'hoidini_queue_capacity{job="hoidini", instance="b:8080"}'
        values: '16x20'
    alert_rule_test:
      - eval_time: 9m
        alertname: HoidiniQueueSaturated
        exp_alerts: []
      - eval_time: 10m
        alertname: HoidiniQueueSaturated
        exp_alerts:
          - exp_labels: {severity: warning, job: hoidini, instance: "a:8080"}
            exp_annotations:
              summary: "hoidini-server a:8080: the queue is 81.25% full"
              description: "The queue has been at least 80% full for 10 minutes: add workers or instances (docs/deploy.md, \"Scaling\")."

  - name: QUEUE_FULL refusals fire at once and clear five minutes after the last
    interval: 1m
    input_series:
      - series: 'hoidini_jobs_rejected_total{job="hoidini", instance="a:8080", reason="QUEUE_FULL"}'
        values: '0 0 0 0 0 4 4 4 4 4 4 4 4 4 4 4'
      - series: 'hoidini_jobs_rejected_total{job="hoidini", instance="a:8080", reason="INVALID_ARGUMENT"}'
        values: '0+3x15'
    alert_rule_test:
      - eval_time: 4m
        alertname: HoidiniQueueFull
        exp_alerts: []
      - eval_time: 5m
        alertname: HoidiniQueueFull
        exp_alerts:
          - exp_labels: {severity: critical, job: hoidini, instance: "a:8080", reason: QUEUE_FULL}
            exp_annotations:
              summary: "hoidini-server a:8080 refuses jobs: the queue is full"
              description: "4 submissions got 429 QUEUE_FULL in the last 5 minutes."
      - eval_time: 15m
        alertname: HoidiniQueueFull
        exp_alerts: []
