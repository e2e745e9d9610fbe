# Grafana data source for docker/compose.yaml: the compose file's Prometheus. The dashboard in
# docker/grafana/dashboards/ names it by its uid, "prometheus".
apiVersion: 1
datasources:
  - name: Prometheus
    uid: prometheus
    type: prometheus
    access: proxy
    url: http://prometheus:9090
    isDefault: true
    editable: false
    jsonData:
      timeInterval: 15s   # the scrape interval of docker/prometheus/prometheus.yml ($__rate_interval)
