# The Table I grid as a Kubernetes Indexed Job: completion index i runs `spark-trainer run --index i`
# (the binary reads JOB_COMPLETION_INDEX). Every run is resumable, so a pod that is evicted and retried
# continues from its checkpoint on the shared volume.
#
# Before applying: build and push an image with spark-trainer on PATH (and spark-agent for the real
# student), plan the experiment onto the volume (`spark-trainer experiment --out /data/exp --plan-only ...`),
# and set `completions` to the number of runs it printed (40 for 8 configurations x 5 seeds).
# Check: kubectl apply --dry-run=client -f scripts/k8s/table1-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: sparkrl-table1
  labels:
    app.kubernetes.io/name: sparkrl-table1
spec:
  completionMode: Indexed
  completions: 40
  parallelism: 8
  backoffLimitPerIndex: 3
  maxFailedIndexes: 5
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sparkrl-table1
    spec:
      restartPolicy: Never
      containers:
        - name: run
          image: sparkrl:latest
          command: ["spark-trainer", "run", "--experiment", "/data/exp"]
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: sparkrl-experiments
