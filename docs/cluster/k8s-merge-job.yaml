# Merge the parts of k8s-sweep-job.yaml into the table (docs/cluster.md).
apiVersion: batch/v1
kind: Job
metadata:
  name: ffp-merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.org/ffp:latest
          command: ["ffp", "merge", "/parts", "--out", "/parts/anymal_b_lf.ffpt", "--spec", "/ffp/data/sweeps/anymal_b_lf.toml"]
          volumeMounts:
            - {name: parts, mountPath: /parts}
      volumes:
        - name: parts
          persistentVolumeClaim: {claimName: ffp-parts}
