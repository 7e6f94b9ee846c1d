# MLflow tracking; null tracking_uri is sqlite:///<absolute working directory>/mlflow.db.
tracking_uri: null
experiment_name: wakeml
