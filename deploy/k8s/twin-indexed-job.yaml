# One twin batch as a Kubernetes Indexed Job: pod i (JOB_COMPLETION_INDEX, 0 to N-1) runs
# shard i+1 of N, then a merge Job joins the parts. Kubernetes has no job dependencies, so
# the two are applied in turn (docs/cluster.md):
#
#   kubectl apply -f deploy/k8s/twin-indexed-job.yaml -l app.kubernetes.io/component=storage
#   kubectl apply -f deploy/k8s/twin-indexed-job.yaml -l app.kubernetes.io/component=shards
#   kubectl wait --for=condition=complete job/twin-shards --timeout=24h
#   kubectl apply -f deploy/k8s/twin-indexed-job.yaml -l app.kubernetes.io/component=merge
#
# What to set: the image (built from this repository, with Mesa's lavapipe for headless
# rendering), TWIN_ARGS, the number of shards N in the two places that must agree
# (`completions` and `--shards`), `parallelism` (how many pods at once) and the volume
# (ReadWriteMany, so that every pod and the merge see the same files).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: twin-results
  labels:
    app.kubernetes.io/name: twin
    app.kubernetes.io/component: storage
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: twin-shards
  labels:
    app.kubernetes.io/name: twin
    app.kubernetes.io/component: shards
spec:
  completionMode: Indexed
  completions: 10          # N shards: must equal --shards below
  parallelism: 10          # pods at once
  backoffLimitPerIndex: 2  # a failed shard is retried alone (Kubernetes >= 1.29; on an
                           # older cluster write backoffLimit: 2 instead of these two)
  maxFailedIndexes: 0      # any shard that still fails fails the Job: no merge of a hole
  template:
    metadata:
      labels:
        app.kubernetes.io/name: twin
        app.kubernetes.io/component: shards
    spec:
      restartPolicy: Never
      containers:
        - name: twin
          image: twin:0.1.0
          env:
            - name: TWIN_ARGS
              value: "--protocol random:10000 --seed 1"
          # JOB_COMPLETION_INDEX is set by the Job controller in every pod of an Indexed Job.
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec twin run $TWIN_ARGS --shard auto --shards 10 --jobs 2
              --out /results/part-$JOB_COMPLETION_INDEX
          resources:
            requests: {cpu: "2", memory: 2Gi}
            limits: {memory: 4Gi}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: twin-results}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: twin-merge
  labels:
    app.kubernetes.io/name: twin
    app.kubernetes.io/component: merge
spec:
  backoffLimit: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: twin
        app.kubernetes.io/component: merge
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: twin:0.1.0
          # twin merge refuses a missing, duplicated or foreign part, naming it.
          command: ["/bin/sh", "-c"]
          args: ["exec twin merge /results/part-* --out /results/merged"]
          resources:
            requests: {cpu: "1", memory: 1Gi}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: twin-results}
