# A parameter sweep on Kubernetes, without cluster code of our own: an Indexed Job of
# `completions` pods, pod I running shard I/N of the grid (hapticsim sweep
# --shard-from-env: I from JOB_COMPLETION_INDEX, which the Job controller sets in each
# pod; N from HAPTICS_SWEEP_SHARDS, which must equal `completions`), each writing its
# rows to the shared volume; then a second Job joins them with hapticsim sweep-merge.
#
#   docker compose -f docker/compose.yaml build        # the image named below
#   kubectl apply -f docker/k8s/sweep-job.yaml          # the volume and the sweep
#   kubectl wait --for=condition=complete --timeout=1h job/haptics-sweep
#   kubectl create job haptics-sweep-merge --from=cronjob/haptics-sweep-merge
#   # the merged file: /sweeps/sweep.csv on the volume (kubectl cp from a pod that mounts it)
#
# The grid (3 learning rates × 10 seeds on the sponge, 10 s each: 30 points) and the
# shard count are examples: change both args and HAPTICS_SWEEP_SHARDS together with
# completions. tests/k8s_manifest_test.py parses this file, checks it against the
# Dockerfile and compose.yaml, and runs these very arguments through hapticsim.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: haptics-sweeps
spec:
  accessModes: ["ReadWriteMany"]   # every shard's pod writes here, maybe from another node
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: haptics-sweep
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 8
  template:
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001            # the image's user (Dockerfile: useradd --uid 10001)
        fsGroup: 10001
      containers:
        - name: sweep
          image: haptic-impedance-lab:1.0.0
          imagePullPolicy: IfNotPresent
          command: ["/app/hapticsim"]
          args:
            - sweep
            - --grid
            - estimator.smnn.alpha=[1,2.8,5]
            - --grid
            - seed=1..10
            - --set
            - environment.name=sponge
            - --duration
            - "10"
            - --jobs
            - "1"                   # one core per pod: the cluster gives the parallelism
            - --shard-from-env
            - --quiet
            - --out
            - /sweeps/shard-$(SHARD_INDEX).csv
          env:
            - name: HAPTICS_SWEEP_SHARDS
              value: "4"            # = spec.completions
            - name: SHARD_INDEX     # for the file name: the same index as JOB_COMPLETION_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
          resources:
            requests:
              cpu: "1"
              memory: 256Mi
            limits:
              memory: 1Gi
          volumeMounts:
            - name: sweeps
              mountPath: /sweeps
      volumes:
        - name: sweeps
          persistentVolumeClaim:
            claimName: haptics-sweeps
---
# The merge, as a template to start once the sweep is complete (kubectl create job
# --from=cronjob/haptics-sweep-merge); suspended, so that it never runs on a schedule.
apiVersion: batch/v1
kind: CronJob
metadata:
  name: haptics-sweep-merge
spec:
  schedule: "0 0 1 1 *"
  suspend: true
  jobTemplate:
    spec:
      backoffLimit: 0               # a missing or overlapping shard is an error to read, not to retry
      template:
        spec:
          restartPolicy: Never
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
            fsGroup: 10001
          containers:
            - name: merge
              image: haptic-impedance-lab:1.0.0
              imagePullPolicy: IfNotPresent
              command: ["/bin/sh", "-c", "/app/hapticsim sweep-merge /sweeps/sweep.csv /sweeps/shard-*.csv"]
              volumeMounts:
                - name: sweeps
                  mountPath: /sweeps
          volumes:
            - name: sweeps
              persistentVolumeClaim:
                claimName: haptics-sweeps
