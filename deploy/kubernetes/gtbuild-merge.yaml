# gtbuild nightly on Kubernetes: the merge, once every shard pod of
# gtbuild-nightly.yaml has ended (docs/nightly.md; run-nightly.sh applies it).
# `gtbuild merge /out` writes the corpus statistics, manifest and report of the
# whole dataset from the shards' results. It refuses (exit 2, naming the shard)
# when a shard is missing, still running or was killed; exit 1 lists the
# sequences that failed. The volumes are mounted where the shards had them.
apiVersion: batch/v1
kind: Job
metadata:
  name: gtbuild-merge
  labels:
    app.kubernetes.io/name: gtbuild
    app.kubernetes.io/component: merge
spec:
  backoffLimit: 0
  ttlSecondsAfterFinished: 604800
  template:
    metadata:
      labels:
        app.kubernetes.io/name: gtbuild
        app.kubernetes.io/component: merge
    spec:
      restartPolicy: Never
      containers:
        - name: gtbuild
          image: registry.example.org/gtbuild:latest
          args: ["merge", "/out"]
          resources:
            requests:
              cpu: "1"
              memory: 2Gi
            limits:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: recordings
              mountPath: /data
              readOnly: true
            - name: dataset
              mountPath: /out
      volumes:
        - name: recordings
          persistentVolumeClaim:
            claimName: recordings
            readOnly: true
        - name: dataset
          persistentVolumeClaim:
            claimName: gtbuild-dataset
