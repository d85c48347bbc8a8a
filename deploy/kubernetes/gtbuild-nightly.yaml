# gtbuild nightly on Kubernetes: N shards as one Indexed Job (docs/nightly.md).
# Pod I runs `gtbuild build /data --out /out --shard auto`, which reads I from
# JOB_COMPLETION_INDEX (set by Kubernetes for an Indexed Job) and N from
# GTBUILD_SHARDS: keep GTBUILD_SHARDS, completions and parallelism equal.
# When the Job has ended, gtbuild-merge.yaml runs `gtbuild merge /out`;
# deploy/kubernetes/run-nightly.sh does both and waits.
#
# The image is the Dockerfile's (ENTRYPOINT gtbuild, so args start with the
# subcommand): docker build -t registry.example.org/gtbuild:TAG . && docker push ...
# then put that name below (and in gtbuild-merge.yaml).
apiVersion: batch/v1
kind: Job
metadata:
  name: gtbuild-shards
  labels:
    app.kubernetes.io/name: gtbuild
    app.kubernetes.io/component: shard
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  # A retry of an index resumes its shard (finished sequences are skipped).
  # Exit 1 (some sequences failed: bad recordings) and 2 (bad command line or
  # configuration) come back on every retry: that index fails at once and the
  # other shards go on; the merge lists the failed sequences.
  backoffLimitPerIndex: 2
  podFailurePolicy:
    rules:
      - action: FailIndex
        onExitCodes:
          containerName: gtbuild
          operator: In
          values: [1, 2]
      - action: Ignore  # evicted or preempted: not the shard's fault
        onPodConditions:
          - type: DisruptionTarget
  ttlSecondsAfterFinished: 604800
  template:
    metadata:
      labels:
        app.kubernetes.io/name: gtbuild
        app.kubernetes.io/component: shard
    spec:
      restartPolicy: Never
      containers:
        - name: gtbuild
          image: registry.example.org/gtbuild:latest
          args: ["--threads", "$(GTBUILD_THREADS)", "build", "/data", "--out", "/out", "--shard", "auto"]
          env:
            - name: GTBUILD_SHARDS
              value: "4"
            - name: GTBUILD_THREADS  # one worker thread per CPU of the limit
              valueFrom:
                resourceFieldRef:
                  containerName: gtbuild
                  resource: limits.cpu
                  divisor: "1"
          resources:
            requests:
              cpu: "4"
              memory: 8Gi
            limits:
              cpu: "4"
              memory: 8Gi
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
