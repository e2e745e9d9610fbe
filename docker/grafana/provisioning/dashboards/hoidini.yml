# Grafana dashboard provider for docker/compose.yaml: loads the dashboards of
# docker/grafana/dashboards/, mounted at /etc/grafana/dashboards, into the folder "hoidini".
apiVersion: 1
providers:
  - name: hoidini
    folder: hoidini
    type: file
    disableDeletion: true
    allowUiUpdates: false
    options:
      path: /etc/grafana/dashboards
