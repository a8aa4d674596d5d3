# A sharded `saltus batch` as a Kubernetes Indexed Job (README, "Kubernetes"); the merge is the
# separate Job of k8s-merge.yaml, applied once this one has ended.
#
#   kubectl apply -f tools/cluster/k8s-batch.yaml
#
# Pod K (JOB_COMPLETION_INDEX, set by Kubernetes) runs shard K of SALTUS_SHARDS (keep it equal
# to `completions`: saltus refuses an index without it) into /data/results/shard-K.jsonl, a
# folder saltus makes, with --resume: a retried pod picks up where its predecessor was killed,
# and the batch's record (/data/results/saltus-batch.json) refuses a pod with another count.
# The image is tools/cluster/Dockerfile's; the volume (a ReadWriteMany claim `saltus-data`)
# holds the manifest, its terrains and the results. An index that fails 3 times leaves the Job
# Failed once the others are done; `kubectl delete job saltus-batch` and apply this again: the
# indexes that were done find their missions done and end at once.
apiVersion: batch/v1
kind: Job
metadata:
  name: saltus-batch
  labels:
    app.kubernetes.io/name: saltus
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 3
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
              exec saltus batch /data/missions.toml
              --out "/data/results/shard-$JOB_COMPLETION_INDEX.jsonl" --jobs 2 --resume
          env:
            - name: SALTUS_SHARDS
              value: "16"
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: saltus-data
