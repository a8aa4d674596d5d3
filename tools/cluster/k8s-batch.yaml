# A sharded `saltus batch` as a Kubernetes Indexed Job, then the merge.
#
#   kubectl apply -f tools/cluster/k8s-batch.yaml
#   kubectl wait --for=condition=complete job/saltus-batch --timeout=2h
#   kubectl apply -f - <<< "$(sed -n '/^# merge-job/,$p' tools/cluster/k8s-batch.yaml | sed 's/^# //')"
#
# Each pod runs shard JOB_COMPLETION_INDEX (set by Kubernetes) of SALTUS_SHARDS (set here to
# the Job's completions) into /data/results/shard-<index>.jsonl on a shared volume, with
# --resume so that a retried pod picks up where its predecessor was killed. The image must hold
# the saltus binary; the volume holds the manifest, its terrains and the results.
apiVersion: batch/v1
kind: Job
metadata:
  name: saltus-batch
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: saltus
          image: saltus:latest
          command: ["sh", "-c"]
          args:
            - saltus batch /data/missions.toml --out /data/results/shard-$JOB_COMPLETION_INDEX.jsonl --jobs 2 --resume
          env:
            - name: SALTUS_SHARDS
              value: "16"
          resources:
            requests: {cpu: "2", memory: 2Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: saltus-data}
# merge-job (apply after the batch completes):
# apiVersion: batch/v1
# kind: Job
# metadata:
#   name: saltus-merge
# spec:
#   template:
#     spec:
#       restartPolicy: Never
#       containers:
#         - name: saltus
#           image: saltus:latest
#           command: ["sh", "-c", "saltus merge /data/results/results.jsonl /data/results/shard-*.jsonl"]
#           volumeMounts:
#             - {name: data, mountPath: /data}
#       volumes:
#         - name: data
#           persistentVolumeClaim: {claimName: saltus-data}
