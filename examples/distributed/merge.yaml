# Joins the parts job.yaml rendered into /parts/frame.png (run it once that Job is complete).
# Exit 2 (a part missing or unreadable) is retried twice, e.g. while a file store catches up.
apiVersion: batch/v1
kind: Job
metadata:
  name: rayq-merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: rayq
          image: registry.example.com/rayq:0.1.0
          command: ["sh", "-c", "exec rayq merge /parts/part*.exr -o /parts/frame.png"]
          volumeMounts:
            - name: parts
              mountPath: /parts
      volumes:
        - name: parts
          persistentVolumeClaim:
            claimName: rayq-parts
