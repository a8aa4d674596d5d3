# The merge of the batch of k8s-batch.yaml (README, "Kubernetes"), applied once that Job has
# ended:
#
#   kubectl apply -f tools/cluster/k8s-merge.yaml
#   kubectl wait --for=condition=complete job/saltus-merge --timeout=30m
#   kubectl logs job/saltus-merge
#
# It writes /data/results/results.jsonl and results.svg only when every mission of the manifest
# is in the shards exactly once; otherwise it fails (exit 2, no retry) and its log names each
# shard to resume.
apiVersion: batch/v1
kind: Job
metadata:
  name: saltus-merge
  labels:
    app.kubernetes.io/name: saltus
spec:
  backoffLimit: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: saltus
    spec:
      restartPolicy: Never
      securityContext:
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: saltus
          image: saltus:latest
          command: ["sh", "-c"]
          args:
            - >-
              exec saltus merge --manifest /data/missions.toml
              /data/results/results.jsonl /data/results/shard-*.jsonl
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: saltus-data
