# gtbuild nightly on Kubernetes: the dataset volume, created once (docs/nightly.md).
#   kubectl apply -f deploy/kubernetes/gtbuild-storage.yaml
# Kept apart from the Jobs so that deleting or re-creating them never touches the
# dataset. Every shard pod writes its sequences into it at the same time, so it
# must be ReadWriteMany (NFS, CephFS, Azure Files, EFS, ...): set the storage
# class of such a provisioner. The recordings are expected in an existing claim
# named "recordings" (any access mode that several pods can mount read-only).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: gtbuild-dataset
  labels:
    app.kubernetes.io/name: gtbuild
spec:
  accessModes: ["ReadWriteMany"]
  # storageClassName: nfs-client
  resources:
    requests:
      storage: 200Gi
