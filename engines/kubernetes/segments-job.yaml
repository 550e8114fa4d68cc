# One clip's segments as a Kubernetes Indexed Job: pod K runs segment K of a plan made
# beforehand on the shared volume, the join runs after the Job completed (docs/segments.md):
#
#   retarget plan --input /data/ref.mp4 --rig /data/subject --segments 8 -o /data/plan.json
#   kubectl apply -f segments-job.yaml && kubectl wait --for=condition=complete job/retarget-segments
#   retarget join /data/plan.json -o /data/ref.retargeted.mp4
#
# completions must equal the plan's segment count. A failed pod is retried (backoffLimit);
# a segment already complete is skipped, so retries and re-applies cost nothing.
# The same Job runs a batch list: replace the command's arguments by
#   ["batch", "/data/jobs.csv", "--row", "$(JOB_COMPLETION_INDEX)"] and set completions to
# the number of rows.
apiVersion: batch/v1
kind: Job
metadata:
  name: retarget-segments
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 4
  backoffLimit: 16
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: retarget
          image: registry.example.com/retarget:latest  # an image with retarget installed
          command: ["retarget"]
          args: ["-q", "--plan", "/data/plan.json", "--segment", "$(JOB_COMPLETION_INDEX)"]
          resources:
            requests: {cpu: "2", memory: 2Gi}
            limits: {cpu: "2", memory: 4Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: retarget-data  # ReadWriteMany: every pod reads the input, writes its segment
