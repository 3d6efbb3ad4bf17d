# An ffp sweep as a Kubernetes Indexed Job (docs/cluster.md): one pod per
# shard, JOB_COMPLETION_INDEX is the shard index, completions is N. The
# parts land on a shared volume; merge with k8s-merge-job.yaml once this
# one is complete (kubectl wait --for=condition=complete job/ffp-sweep).
apiVersion: batch/v1
kind: Job
metadata:
  name: ffp-sweep
spec:
  completionMode: Indexed
  completions: 8          # N: keep equal to the /8 below
  parallelism: 8
  backoffLimit: 16        # a failed shard is retried; parts are written atomically
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: registry.example.org/ffp:latest   # an image with the ffp binary and data/
          command: ["/bin/sh", "-c"]
          args:
            - >-
              ffp sweep /ffp/data/sweeps/anymal_b_lf.toml --quiet
              --shard-from-env JOB_COMPLETION_INDEX/8
              --out /parts/part-${JOB_COMPLETION_INDEX}.ffpp
          env:
            - name: RAYON_NUM_THREADS
              value: "4"
          resources:
            requests: {cpu: "4", memory: "1Gi"}
          volumeMounts:
            - {name: parts, mountPath: /parts}
      volumes:
        - name: parts
          persistentVolumeClaim: {claimName: ffp-parts}   # ReadWriteMany
